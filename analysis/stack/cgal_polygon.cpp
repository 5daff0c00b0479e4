#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>

#include "stack/stack.hpp"

namespace vff::stack {

std::pair<double, bool> polygon_area(const std::vector<std::pair<double, double>>& vertices) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  CGAL::Polygon_2<K> poly;
  for (const auto& [x, y] : vertices) poly.push_back(K::Point_2(x, y));
  return {CGAL::to_double(poly.area()), poly.is_simple()};
}

}  // namespace vff::stack
