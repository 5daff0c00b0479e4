// LoopB's member templates on double: the right-hand side, the roots' evaluation and the
// impact map (definitions in loop_b.hxx).
#include "closed_loop/loop_b.hxx"

namespace vff {

template bool LoopB::evaluate_t<double>(double, const double*, int, EvalT<double>&, const GainsT<double>&);
template void LoopB::state_rate<double>(const double*, const EvalT<double>&, double*) const;
template void LoopB::impact_reset<double>(const EvalT<double>&, const double&, double, double*, double&, double&) const;

}  // namespace vff
