// JSON encoders of the viewer's results (view.hpp), declared in app/json.hpp.
#include "boodle/app/json.hpp"

namespace boodle::app {

using nlohmann::json;

namespace {
json vec3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }
}  // namespace

json to_json(const ProjectOverview& o) {
  return {{"project", o.project.string()},
          {"exists", o.exists},
          {"catalogue", store::to_json(o.catalogue)}};
}

json to_json(const StateSummary& s) {
  const auto& g = s.grid;
  json axes = json::array();
  for (int a = 0; a < 3; ++a) axes.push_back(vec3(g.direction.col(a)));
  return {{"series", s.state.series},
          {"index", s.state.index},
          {"name", s.state_name},
          {"time_h", s.state.time_h ? json(*s.state.time_h) : json(nullptr)},
          {"label", s.state.label},
          {"state_id", s.state.id},
          {"scan_id", s.state.scan_id},
          {"source_path", s.source_path},
          {"cache_key", s.cache_key},
          {"stats", s.stats},
          {"voxels", s.voxels},
          {"mesh", {{"vertices", s.mesh_vertices}, {"triangles", s.mesh_triangles}}},
          {"grid",
           {{"size", g.size},
            {"spacing_um", vec3(g.spacing_um)},
            {"origin_um", vec3(g.origin_um)},
            {"axes", axes}}},
          {"bounds_um", {{"min", vec3(s.bounds_min_um)}, {"max", vec3(s.bounds_max_um)}}},
          {"grey", {{"min", s.grey_min}, {"max", s.grey_max}}}};
}

json to_json(const PickResult& r) {
  if (!r.hit)
    return {{"state", r.state_name},  {"hit", false},        {"voxel", nullptr},
            {"position_um", nullptr}, {"entry_um", nullptr}, {"grey", nullptr},
            {"distance_um", nullptr}};
  return {{"state", r.state_name},
          {"hit", true},
          {"voxel", r.voxel},
          {"position_um", vec3(r.position_um)},
          {"entry_um", vec3(r.entry_um)},
          {"grey", r.grey},
          {"distance_um", r.distance_um}};
}

json to_json(const BrowseListing& l) {
  json roots = json::array();
  for (const auto& r : l.roots) roots.push_back(r.string());
  json entries = json::array();
  for (const auto& e : l.entries) {
    const auto format = browse_format_name(e.format);
    entries.push_back({{"name", e.name},
                       {"kind", e.folder ? "dir" : "file"},
                       {"format", format.empty() ? json(nullptr) : json(std::string(format))}});
  }
  return {{"path", l.path.string()},
          {"parent", l.parent ? json(l.parent->string()) : json(nullptr)},
          {"roots", roots},
          {"entries", entries}};
}

}  // namespace boodle::app
