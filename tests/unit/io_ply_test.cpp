// The PLY header check before VTK (src/io/ply_header.hpp): a header VTK's reader would crash on
// is refused with one line naming the file. Found by tests/fuzz/store_fuzz.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "boodle/io/mesh_io.hpp"

namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& name, const std::string& bytes) {
  const fs::path p = fs::temp_directory_path() / (std::to_string(::getpid()) + "-" + name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

std::string refusal(const std::string& bytes) {
  const fs::path p = write("bad.ply", bytes);
  auto mesh = boodle::io::read_mesh_ply(p);
  fs::remove(p);
  EXPECT_FALSE(mesh.has_value());
  if (mesh) return "";
  const std::string m = mesh.error().message();
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(m.find("bad.ply"), std::string::npos) << m;
  return m;
}

const std::string kHead = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n";

TEST(IoPly, AVertexElementWithoutCoordinatesIsRefused) {
  // The fuzz finding: VTK's find_element segfaulted on this header.
  const std::string m = refusal(kHead + "proace 1\nproperty list uchar uint vertex_indices\n"
                                        "end_header\n" + std::string(40, '\0'));
  EXPECT_NE(m.find("header"), std::string::npos) << m;
  EXPECT_NE(refusal(kHead + "element face 1\nend_header\n").find("x, y and z"), std::string::npos);
}

TEST(IoPly, CountsPastTheDataAndUnknownTypesAreRefused) {
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  EXPECT_NE(refusal("ply\nformat binary_little_endian 1.0\nelement vertex 2147483647\n" + xyz +
                    "end_header\n")
                .find("more elements"),
            std::string::npos);
  EXPECT_NE(refusal(kHead + "property float128 x\nend_header\n").find("unknown property type"),
            std::string::npos);
  EXPECT_NE(refusal(kHead + xyz).find("end_header"), std::string::npos);
  EXPECT_NE(refusal("ply\nelement vertex 1\n" + xyz + "end_header\n0 0 0\n").find("format"),
            std::string::npos);
}

// Fuzz findings (docs/testing.md): VTK's reader trusts the rows after a valid header. A short
// ASCII row (a NUL byte ends its words) and a binary face list count past the data segfaulted
// in vtkPLY; Boodle walks the rows first and names the element and row.
TEST(IoPly, RowsThatDoNotMatchTheHeaderAreRefused) {
  const std::string ascii_head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                 "property float y\nproperty float z\nelement face 1\n"
                                 "property list uchar int vertex_indices\nend_header\n";
  std::string m = refusal(ascii_head + "0 0 0\n1 " + std::string(1, '\3') + std::string(1, '\0') +
                          "0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(m.find("element 'vertex' row 1"), std::string::npos) << m;
  m = refusal(ascii_head + "0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n");
  EXPECT_NE(m.find("a list 'vertex_indices' of 4 values"), std::string::npos) << m;
  m = refusal(ascii_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  EXPECT_NE(m.find("vertex 7 of 3"), std::string::npos) << m;
  m = refusal(ascii_head + "0 0 0\n1 0 0\n");
  EXPECT_NE(m.find("element 'vertex' row 2"), std::string::npos) << m;

  // Binary: three vertices, then a face whose list count (200) runs past the data.
  const std::string bin_head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                               "property float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar uint vertex_indices\n"
                               "end_header\n";
  std::string body(36, '\0');
  m = refusal(bin_head + body + std::string(1, char(200)) + std::string(12, '\0'));
  EXPECT_NE(m.find("element 'face' row 0"), std::string::npos) << m;
  EXPECT_NE(m.find("200 values"), std::string::npos) << m;
  // A face naming vertex 9 of 3.
  std::string face = std::string(1, '\3') + std::string(4, '\0') + std::string(1, '\1') +
                     std::string(3, '\0') + std::string(1, '\11') + std::string(3, '\0');
  m = refusal(bin_head + body + face);
  EXPECT_NE(m.find("vertex 9 of 3"), std::string::npos) << m;
  // Big-endian counts read the right way round: the same face with index 2 reads.
  const std::string big_head = "ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
                               "property float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar uint vertex_indices\n"
                               "end_header\n";
  const std::string big_face = std::string(1, '\3') + std::string(3, '\0') + "\1" +
                               std::string(3, '\0') + "\2" + std::string(4, '\0');
  const fs::path p = write("big.ply", big_head + body + big_face);
  auto mesh = boodle::io::read_mesh_ply(p);
  fs::remove(p);
  ASSERT_TRUE(mesh) << mesh.error().message();
  EXPECT_EQ(mesh->triangles.size(), 1U);
}

TEST(IoPly, AValidMeshStillReads) {
  const fs::path p = write("ok.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                     "property float y\nproperty float z\nelement face 1\n"
                                     "property list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  auto mesh = boodle::io::read_mesh_ply(p);
  fs::remove(p);
  ASSERT_TRUE(mesh) << mesh.error().message();
  EXPECT_EQ(mesh->vertices_um.size(), 3U);
  EXPECT_EQ(mesh->triangles.size(), 1U);
}

// A scan's cloud and mesh blobs, as write_cloud_ply and write_mesh_ply write them, read back
// without VTK: the cloud whole, the mesh's sizes from its header (what read_mesh_ply counts). A
// PLY of another shape, or cut short, is refused.
TEST(IoPly, BoodlesOwnCloudAndMeshPlysReadBack) {
  boodle::preprocess::VoxelCloud cloud;
  for (int i = 0; i < 5; ++i)
    cloud.push_back(0.5F * i, -1.25F * i, 1e3F + i, 0.1F * i, static_cast<std::uint8_t>(1 + i % 2));
  const fs::path c = write("cloud.ply", "");
  ASSERT_TRUE(boodle::io::write_cloud_ply(cloud, c));
  auto back = boodle::io::read_cloud_ply(c);
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(back->x_um, cloud.x_um);
  EXPECT_EQ(back->y_um, cloud.y_um);
  EXPECT_EQ(back->z_um, cloud.z_um);
  EXPECT_EQ(back->grey, cloud.grey);
  EXPECT_EQ(back->label, cloud.label);
  fs::resize_file(c, fs::file_size(c) - 1);
  EXPECT_FALSE(boodle::io::read_cloud_ply(c));
  fs::remove(c);

  boodle::preprocess::TriangleMesh mesh;
  mesh.vertices_um = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}};
  const fs::path m = write("mesh.ply", "");
  ASSERT_TRUE(boodle::io::write_mesh_ply(mesh, m));
  auto counts = boodle::io::read_mesh_ply_counts(m);
  ASSERT_TRUE(counts) << counts.error().message();
  EXPECT_EQ(counts->vertices, 4U);
  EXPECT_EQ(counts->triangles, 3U);
  EXPECT_FALSE(boodle::io::read_cloud_ply(m));  // a mesh is not a cloud
  fs::remove(m);

  const fs::path ascii = write("ascii.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                            "property float y\nproperty float z\nelement face 1\n"
                                            "property list uchar int vertex_indices\nend_header\n"
                                            "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_FALSE(boodle::io::read_mesh_ply_counts(ascii));  // not Boodle's: read_mesh_ply reads it
  fs::remove(ascii);
}

}  // namespace
