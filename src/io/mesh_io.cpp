#include "boodle/io/mesh_io.hpp"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPLYReader.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLPolyDataWriter.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>

#include "ply_header.hpp"

namespace boodle::io {
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "PLY writer assumes little endian");

namespace {

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

Expected<void> write_all(const fs::path& path, const std::string& header, const std::string& body) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return make_error(ErrorCode::kIo, path.string(), "cannot create file");
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  f.write(body.data(), static_cast<std::streamsize>(body.size()));
  f.close();
  if (!f) return make_error(ErrorCode::kIo, path.string(), "write failed");
  return ok();
}

vtkSmartPointer<vtkPolyData> to_vtk(const preprocess::TriangleMesh& mesh) {
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices_um.size()));
  for (std::size_t v = 0; v < mesh.vertices_um.size(); ++v) {
    const auto& p = mesh.vertices_um[v];
    points->SetPoint(static_cast<vtkIdType>(v), p[0], p[1], p[2]);
  }
  vtkNew<vtkCellArray> cells;
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    cells->InsertNextCell(3, ids);
  }
  poly->SetPoints(points);
  poly->SetPolys(cells);
  return poly;
}

Expected<void> write_vtp(vtkPolyData* poly, const fs::path& path) {
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1) return make_error(ErrorCode::kIo, path.string(), "cannot write .vtp");
  return ok();
}

// The headers write_cloud_ply and write_mesh_ply write; their readers accept exactly these.
std::string cloud_ply_header(std::size_t vertices) {
  return "ply\nformat binary_little_endian 1.0\ncomment Boodle voxel cloud, um, LPS\nelement vertex " +
         std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty float grey\n"
         "property uchar label\nend_header\n";
}
constexpr std::size_t kCloudVertexBytes = 4 * 4 + 1;

std::string mesh_ply_header(std::size_t vertices, std::size_t triangles) {
  return "ply\nformat binary_little_endian 1.0\ncomment Boodle tissue surface, um, LPS\n"
         "element vertex " +
         std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(triangles) + "\nproperty list uchar uint vertex_indices\nend_header\n";
}
constexpr std::size_t kMeshVertexBytes = 3 * 4, kMeshTriangleBytes = 1 + 3 * 4;

// The count after `key` ("element vertex ") in a header, 0 when absent or not a number.
std::size_t count_after(const std::string& header, std::string_view key) {
  const auto at = header.find(key);
  if (at == std::string::npos) return 0;
  std::size_t n = 0;
  for (std::size_t i = at + key.size(); i < header.size() && header[i] >= '0' && header[i] <= '9';
       ++i)
    n = n * 10 + static_cast<std::size_t>(header[i] - '0');
  return n;
}

// A file's PLY header through "end_header\n" and the file's size: kFormat without one.
struct HeaderAndSize {
  std::string header;
  std::uintmax_t file_bytes = 0;
};
Expected<HeaderAndSize> read_ply_header(std::ifstream& in, const fs::path& path) {
  std::error_code ec;
  HeaderAndSize out{std::string(detail::kMaxPlyHeaderBytes, '\0'), fs::file_size(path, ec)};
  if (!in || ec) return make_error(ErrorCode::kIo, path.string(), "cannot open the file");
  in.read(out.header.data(), static_cast<std::streamsize>(out.header.size()));
  out.header.resize(static_cast<std::size_t>(in.gcount()));
  constexpr std::string_view kEnd = "end_header\n";
  const auto end = out.header.find(kEnd);
  if (end == std::string::npos)
    return make_error(ErrorCode::kFormat, path.string(), "no PLY header", "a PLY file");
  out.header.resize(end + kEnd.size());
  in.clear();
  in.seekg(static_cast<std::streamoff>(out.header.size()));
  return out;
}

Error not_boodle_ply(const fs::path& path, std::string_view what) {
  return make_error(ErrorCode::kFormat, path.string(),
                    "not a " + std::string(what) + " PLY as Boodle writes it",
                    "the header and size write_" + std::string(what) + "_ply writes");
}

}  // namespace

Expected<void> write_cloud_ply(const preprocess::VoxelCloud& cloud, const fs::path& path) {
  const std::string header = cloud_ply_header(cloud.size());
  std::string body;
  body.reserve(cloud.size() * 17);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    put(body, cloud.x_um[i]);
    put(body, cloud.y_um[i]);
    put(body, cloud.z_um[i]);
    put(body, cloud.grey[i]);
    put(body, cloud.label[i]);
  }
  return write_all(path, header, body);
}

Expected<void> write_mesh_ply(const preprocess::TriangleMesh& mesh, const fs::path& path) {
  const std::string header = mesh_ply_header(mesh.vertices_um.size(), mesh.triangles.size());
  std::string body;
  body.reserve(mesh.vertices_um.size() * 12 + mesh.triangles.size() * 13);
  for (const auto& v : mesh.vertices_um) {
    for (float c : v) put(body, c);
  }
  for (const auto& t : mesh.triangles) {
    put(body, static_cast<std::uint8_t>(3));
    for (std::uint32_t i : t) put(body, i);
  }
  return write_all(path, header, body);
}

Expected<preprocess::VoxelCloud> read_cloud_ply(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  auto head = read_ply_header(in, path);
  if (!head) return head.error();
  const std::size_t n = count_after(head->header, "element vertex ");
  if (head->header != cloud_ply_header(n) ||
      head->file_bytes != head->header.size() + n * kCloudVertexBytes)
    return not_boodle_ply(path, "cloud");
  std::string body(n * kCloudVertexBytes, '\0');
  if (!in.read(body.data(), static_cast<std::streamsize>(body.size())))
    return make_error(ErrorCode::kIo, path.string(), "read failed");
  preprocess::VoxelCloud cloud;
  cloud.x_um.resize(n);
  cloud.y_um.resize(n);
  cloud.z_um.resize(n);
  cloud.grey.resize(n);
  cloud.label.resize(n);
  float* columns[4] = {cloud.x_um.data(), cloud.y_um.data(), cloud.z_um.data(), cloud.grey.data()};
  for (std::size_t i = 0; i < n; ++i) {
    const char* vertex = body.data() + i * kCloudVertexBytes;
    for (int c = 0; c < 4; ++c) std::memcpy(columns[c] + i, vertex + 4 * c, 4);
    cloud.label[i] = static_cast<std::uint8_t>(vertex[16]);
  }
  return cloud;
}

Expected<MeshCounts> read_mesh_ply_counts(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  auto head = read_ply_header(in, path);
  if (!head) return head.error();
  const MeshCounts counts{count_after(head->header, "element vertex "),
                          count_after(head->header, "element face ")};
  if (head->header != mesh_ply_header(counts.vertices, counts.triangles) ||
      head->file_bytes != head->header.size() + counts.vertices * kMeshVertexBytes +
                              counts.triangles * kMeshTriangleBytes)
    return not_boodle_ply(path, "mesh");
  return counts;
}

Expected<preprocess::TriangleMesh> read_mesh_ply(const fs::path& path) {
  if (std::error_code ec; !fs::exists(path, ec))
    return make_error(ErrorCode::kNotFound, path.string(),
                      ec ? "cannot look it up: " + ec.message() : "no such file");
  // VTK's reader crashes on broken headers and trusts the data: Boodle checks both first.
  auto facts = detail::check_ply(path);
  if (!facts) return facts.error();
  vtkNew<vtkPLYReader> reader;
  if (reader->CanReadFile(path.c_str()) == 0) {
    return make_error(ErrorCode::kFormat, path.string(), "not a PLY file", "a PLY mesh");
  }
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  preprocess::TriangleMesh mesh;
  vtkPoints* points = poly->GetPoints();
  if (points == nullptr) return mesh;
  mesh.vertices_um.resize(static_cast<std::size_t>(points->GetNumberOfPoints()));
  for (vtkIdType v = 0; v < points->GetNumberOfPoints(); ++v) {
    double p[3];
    points->GetPoint(v, p);
    mesh.vertices_um[static_cast<std::size_t>(v)] = {static_cast<float>(p[0]),
                                                     static_cast<float>(p[1]),
                                                     static_cast<float>(p[2])};
  }
  vtkNew<vtkIdList> ids;
  vtkCellArray* polys = poly->GetPolys();
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    for (vtkIdType c = 0; c < ids->GetNumberOfIds(); ++c) {
      if (ids->GetId(c) < 0 || ids->GetId(c) >= points->GetNumberOfPoints()) {
        return make_error(ErrorCode::kFormat, path.string(),
                          "a face names vertex " + std::to_string(ids->GetId(c)) + " of " +
                              std::to_string(points->GetNumberOfPoints()),
                          "vertex indices below the vertex count");
      }
    }
    // Fan-triangulate polygons with more than three corners.
    for (vtkIdType c = 2; c < ids->GetNumberOfIds(); ++c) {
      mesh.triangles.push_back({static_cast<std::uint32_t>(ids->GetId(0)),
                                static_cast<std::uint32_t>(ids->GetId(c - 1)),
                                static_cast<std::uint32_t>(ids->GetId(c))});
    }
  }
  return mesh;
}

Expected<void> write_cloud_vtp(const preprocess::VoxelCloud& cloud, const fs::path& path) {
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(cloud.size()));
  vtkNew<vtkFloatArray> grey;
  grey->SetName("grey");
  grey->SetNumberOfTuples(static_cast<vtkIdType>(cloud.size()));
  vtkNew<vtkUnsignedCharArray> label;
  label->SetName("label");
  label->SetNumberOfTuples(static_cast<vtkIdType>(cloud.size()));
  vtkNew<vtkCellArray> verts;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto id = static_cast<vtkIdType>(i);
    points->SetPoint(id, cloud.x_um[i], cloud.y_um[i], cloud.z_um[i]);
    grey->SetValue(id, cloud.grey[i]);
    label->SetValue(id, cloud.label[i]);
    verts->InsertNextCell(1, &id);
  }
  poly->SetPoints(points);
  poly->SetVerts(verts);
  poly->GetPointData()->AddArray(grey);
  poly->GetPointData()->AddArray(label);
  return write_vtp(poly, path);
}

Expected<void> write_mesh_vtp(const preprocess::TriangleMesh& mesh, const fs::path& path) {
  auto poly = to_vtk(mesh);
  return write_vtp(poly, path);
}

}  // namespace boodle::io
