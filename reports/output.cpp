// placeholder, replaced by the trajectory/summary writers
namespace vff::reports { int placeholder() { return 0; } }
