// Anchor of the iif_nodes library: node recipes join it from each area's CMakeLists.txt.
namespace iif {
const char* builtin_nodes_library() { return "iif_nodes"; }
}  // namespace iif
