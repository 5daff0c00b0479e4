#include "run_json.hpp"

#include <variant>

namespace vff {

nlohmann::json event_data_json(const EventData& d) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : d) std::visit([&j, &k = key](const auto& v) { j[k] = v; }, value);
  return j;
}

nlohmann::json event_json(const Event& e) {
  return {{"t", e.t},
          {"kind", e.name()},
          {"terminal", e.terminal},
          {"mode_before", e.mode_before},
          {"mode_after", e.mode_after},
          {"data", event_data_json(e.data)}};
}

nlohmann::json stats_json(const IntegratorStats& s) {
  return {{"steps", s.steps},
          {"rhs_evals", s.rhs_evals},
          {"rhs_evals_for_jacobian", s.rhs_evals_jac},
          {"jacobian_evals", s.jac_evals},
          {"linear_solver_setups", s.lin_setups},
          {"root_function_evals", s.root_evals},
          {"error_test_failures", s.err_test_fails},
          {"nonlinear_iterations", s.nonlin_iters},
          {"nonlinear_convergence_failures", s.nonlin_conv_fails},
          {"restarts", s.restarts},
          {"camera_frames", s.clock_ticks},
          {"camera_frame_restarts", s.clock_restarts},
          {"wall_time_s", s.wall_time}};
}

}  // namespace vff
