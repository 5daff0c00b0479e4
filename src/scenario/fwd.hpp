// Forward declarations of the loader's Reader and Section (scenario/reader.hpp), for headers
// that declare a section reader without including the loader.
#pragma once

namespace vff::scenario {
class Reader;
struct Section;
}  // namespace vff::scenario
