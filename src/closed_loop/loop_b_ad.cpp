// LoopB's member templates on ADp: the gain sensitivities' right-hand side and event
// derivatives (loop_b_sens.cpp; definitions in loop_b.hxx).
#include "closed_loop/loop_b.hxx"

namespace vff {

template bool LoopB::evaluate_t<ADp>(double, const ADp*, int, EvalT<ADp>&, const GainsT<ADp>&);
template void LoopB::state_rate<ADp>(const ADp*, const EvalT<ADp>&, ADp*) const;
template void LoopB::impact_reset<ADp>(const EvalT<ADp>&, const ADp&, double, ADp*, ADp&, ADp&) const;

}  // namespace vff
