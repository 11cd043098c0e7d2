#include <nlohmann/json.hpp>

#include "boodle/store/project.hpp"

namespace boodle::store {

nlohmann::json to_json(const Catalogue& catalogue) {
  using nlohmann::json;
  json series = json::array();
  for (const CatalogueSeries& s : catalogue.series) {
    json states = json::array();
    for (const CatalogueState& st : s.states) {
      json blobs = json::object();
      for (const ScanBlob& b : st.blobs) {
        blobs[b.role] = {{"hash", b.blob.hash},
                         {"path", b.blob.relative_path},
                         {"size_bytes", b.blob.size_bytes},
                         {"media_type", b.blob.media_type}};
      }
      // The store only accepts valid JSON, so this parse cannot fail on a healthy catalogue.
      json stats = json::parse(st.stats_json.empty() ? "{}" : st.stats_json, nullptr, false);
      if (stats.is_discarded()) stats = st.stats_json;
      states.push_back({{"index", st.index},
                        {"time_h", st.time_h ? json(*st.time_h) : json(nullptr)},
                        {"label", st.label},
                        {"scan",
                         {{"id", st.scan_id},
                          {"cache_key", st.cache_key},
                          {"source_path", st.source_path},
                          {"stats", std::move(stats)},
                          {"blobs", std::move(blobs)}}}});
    }
    series.push_back({{"name", s.name}, {"states", std::move(states)}});
  }
  return {{"project",
           {{"name", catalogue.project_name},
            {"path", catalogue.dir.string()},
            {"schema_version", catalogue.schema_version}}},
          {"series", std::move(series)}};
}

}  // namespace boodle::store
