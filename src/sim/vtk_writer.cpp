#include "boodle/sim/vtk_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "boodle/core/fs.hpp"

namespace boodle::sim {

namespace {

template <class F>
void data_array(std::string& out, const char* type, const char* name, int components, std::size_t n,
                F value) {
  out += fmt::format(
      "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n", type,
      name, components);
  for (std::size_t i = 0; i < n; ++i) {
    value(out, i);
    out += (i + 1) % 8 == 0 ? '\n' : ' ';
  }
  out += "\n</DataArray>\n";
}

/// One vertex per point: the <Verts> section of n points.
void verts(std::string& s, std::size_t n) {
  s += "<Verts>\n";
  data_array(s, "Int64", "connectivity", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", i); });
  data_array(s, "Int64", "offsets", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", i + 1); });
  s += "</Verts>\n";
}

std::string particles_vtp(const World& w) {
  const Particles& p = w.particles;
  const std::size_t n = p.size();
  std::string s;
  s.reserve(n * 64 + 1024);
  s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n<PolyData>\n";
  s += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n<Points>\n", n, n);
  data_array(s, "Float32", "Points", 3, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{} {} {}", p.x[i], p.y[i], p.z[i]);
  });
  s += "</Points>\n<PointData Scalars=\"cell\">\n";
  data_array(s, "UInt32", "cell", 1, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", w.cells.slot[p.cell[i]]);
  });
  data_array(s, "UInt32", "type", 1, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", w.cells.type[p.cell[i]]);
  });
  data_array(s, "Float32", "radius_um", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", p.radius_um[i]); });
  data_array(s, "Float32", "tensile_stress", 1, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", w.cells.tensile_stress[p.cell[i]]);
  });
  data_array(s, "Float32", "velocity_um_per_s", 3, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{} {} {}", p.vx[i], p.vy[i], p.vz[i]);
  });
  s += "</PointData>\n";
  verts(s, n);
  s += "</Piece>\n</PolyData>\n</VTKFile>\n";
  return s;
}

std::string cells_vtp(const Model& m, const World& w) {
  const Cells& c = w.cells;
  const Bonds& b = w.bonds;
  const std::size_t n = c.size(), nb = b.size();
  std::string s;
  s.reserve(n * 128 + nb * 32 + 1024);
  s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n<PolyData>\n";
  s += fmt::format(
      "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\">\n<Points>\n", n, n,
      nb);
  data_array(s, "Float32", "Points", 3, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{} {} {}", c.cx[i], c.cy[i], c.cz[i]);
  });
  s += "</Points>\n<PointData Scalars=\"tensile_stress\">\n";
  data_array(s, "UInt32", "cell", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", c.slot[i]); });
  data_array(s, "UInt32", "type", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", c.type[i]); });
  // Per-cell outputs, one value per cell, as stored.
  const std::pair<const char*, const std::vector<float>*> outputs[] = {
      {"volume_um3", &c.volume_um3},
      {"stress", &c.stress},
      {"tensile_stress", &c.tensile_stress},
      {"pressure", &c.pressure}};
  for (const auto& output : outputs) {
    // Not a structured binding: clang 14 (the fuzz preset) cannot capture one in a lambda.
    const std::vector<float>& column = *output.second;
    data_array(s, "Float32", output.first, 1, n,
               [&](std::string& o, std::size_t i) { o += fmt::format("{}", column[i]); });
  }
  data_array(s, "Float32", "collider_force", 1, n, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", i < c.collider_force.size() ? c.collider_force[i] : 0.0f);
  });
  data_array(s, "Float32", "morphogen", 1, n,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", c.field_value[i]); });
  data_array(s, "Float32", "radius_um", 1, n, [&](std::string& o, std::size_t i) {
    const ShellTemplate& t = m.shells[m.types[c.type[i]].shell];
    o += fmt::format("{}",
                     c.scale_um[i] * (t.particles == 1 ? 1.0f : 1.0f + t.particle_radius_unit));
  });
  s += "</PointData>\n";
  verts(s, n);
  s += "<Lines>\n";
  data_array(s, "Int64", "connectivity", 1, 2 * nb, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", i % 2 ? b.cell_b[i / 2] : b.cell_a[i / 2]);
  });
  data_array(s, "Int64", "offsets", 1, nb,
             [&](std::string& o, std::size_t i) { o += fmt::format("{}", 2 * (i + 1)); });
  s += "</Lines>\n<CellData>\n";
  // Point data covers verts; the bond tension is per line, padded after the verts.
  data_array(s, "Float32", "bond_tension", 1, n + nb, [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", i < n ? 0.0f : b.tension[i - n]);
  });
  s += "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return s;
}

std::string field_vti(const FieldSpec& f, const FieldState& st) {
  std::string s;
  s.reserve(st.value.size() * 12 + 512);
  const auto ext = fmt::format("0 {} 0 {} 0 {}", f.dims[0] - 1, f.dims[1] - 1, f.dims[2] - 1);
  s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n";
  s += fmt::format("<ImageData WholeExtent=\"{}\" Origin=\"{} {} {}\" Spacing=\"{} {} {}\">\n", ext,
                   f.origin_um[0], f.origin_um[1], f.origin_um[2], f.spacing_um, f.spacing_um,
                   f.spacing_um);
  s += fmt::format("<Piece Extent=\"{}\">\n<PointData Scalars=\"{}\">\n", ext, f.name);
  data_array(s, "Float32", f.name.c_str(), 1, st.value.size(), [&](std::string& o, std::size_t i) {
    o += fmt::format("{}", static_cast<float>(st.value[i]));
  });
  s += "</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
  return s;
}

}  // namespace

VtkSeriesWriter::VtkSeriesWriter(std::filesystem::path dir, std::string prefix)
    : dir_(std::move(dir)), prefix_(std::move(prefix)) {}

Expected<void> VtkSeriesWriter::write_frame(const Model& model, const World& world) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec)
    return make_error(ErrorCode::kIo, dir_.string(),
                      "cannot create the output folder: " + ec.message());
  const std::size_t frame = times_.size();
  const std::string pname = fmt::format("{}_particles_{:06d}.vtp", prefix_, frame);
  const std::string cname = fmt::format("{}_cells_{:06d}.vtp", prefix_, frame);
  if (auto r = write_file_atomic(dir_ / pname, particles_vtp(world)); !r) return r;
  if (auto r = write_file_atomic(dir_ / cname, cells_vtp(model, world)); !r) return r;
  fields_ = std::min(model.fields.size(), world.fields.size());
  for (std::size_t f = 0; f < fields_; ++f) {
    const std::string fname = fmt::format("{}_field_{}_{:06d}.vti", prefix_, f, frame);
    if (auto r = write_file_atomic(dir_ / fname, field_vti(model.fields[f], world.fields[f])); !r) {
      return r;
    }
  }
  times_.push_back(world.time_s);
  std::string pvd =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (std::size_t f = 0; f < times_.size(); ++f) {
    pvd += fmt::format("<DataSet timestep=\"{}\" part=\"0\" file=\"{}_particles_{:06d}.vtp\"/>\n",
                       times_[f], prefix_, f);
    pvd += fmt::format("<DataSet timestep=\"{}\" part=\"1\" file=\"{}_cells_{:06d}.vtp\"/>\n",
                       times_[f], prefix_, f);
    for (std::size_t k = 0; k < fields_; ++k) {
      pvd += fmt::format("<DataSet timestep=\"{}\" part=\"{}\" file=\"{}_field_{}_{:06d}.vti\"/>\n",
                         times_[f], 2 + k, prefix_, k, f);
    }
  }
  pvd += "</Collection>\n</VTKFile>\n";
  return write_file_atomic(dir_ / (prefix_ + ".pvd"), pvd);
}

}  // namespace boodle::sim
