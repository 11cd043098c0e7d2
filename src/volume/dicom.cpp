// DICOM series: discovery, geometry checks (gantry tilt, uneven slices), reading and writing.
#include <gdcmScanner.h>
#include <gdcmUIDGenerator.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImageFileReader.h>
#include <itkImageSeriesReader.h>
#include <itkImageSeriesWriter.h>
#include <itkMetaDataObject.h>
#include <itkNumericSeriesFileNames.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "boodle/core/units.hpp"
#include "detail.hpp"
#include "dicom_walk.hpp"
#include "header_check.hpp"
#include "itk_bridge.hpp"

namespace boodle::volume::detail {
namespace {

Eigen::Vector3d parse_triplet(const char* text, bool* okay) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  *okay = false;
  if (text == nullptr) return v;
  std::string s(text);
  for (char& c : s) {
    if (c == '\\') c = ' ';
  }
  std::istringstream in(s);
  in >> v[0] >> v[1] >> v[2];
  *okay = !in.fail();
  return v;
}

bool parse_orientation(const char* text, Eigen::Vector3d* row, Eigen::Vector3d* col) {
  if (text == nullptr) return false;
  std::string s(text);
  for (char& c : s) {
    if (c == '\\') c = ' ';
  }
  std::istringstream in(s);
  in >> (*row)[0] >> (*row)[1] >> (*row)[2] >> (*col)[0] >> (*col)[1] >> (*col)[2];
  return !in.fail();
}

/// Where the slices of a series lie: their ImagePositionPatient (mm, LPS) in file order (GDCM
/// sorts them along the slice normal) and the unit normal of ImageOrientationPatient.
struct SliceStack {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> positions_mm;
  /// 0 when the slices stack along the normal; otherwise the angle (degrees) between the normal
  /// and the line from the first slice's position to the last one's.
  double tilt_deg = 0.0;
};

// Real series sometimes have tilted gantries or missing slices. ITK would read either onto a
// regular, untilted grid and silently misplace every voxel. A tilt is measured here (and
// corrected after the read, see detilt); duplicate positions and uneven gaps are refused.
// nullopt: the slices state no usable positions, and ITK's defaults stand.
Expected<std::optional<SliceStack>> check_slice_geometry(const DicomSeries& series) {
  if (series.files.size() < 2) return std::optional<SliceStack>();
  const gdcm::Tag ipp(0x0020, 0x0032);
  const gdcm::Tag iop(0x0020, 0x0037);
  gdcm::Scanner scanner;
  scanner.AddTag(ipp);
  scanner.AddTag(iop);
  std::vector<std::string> names;
  names.reserve(series.files.size());
  for (const auto& f : series.files) names.push_back(f.string());
  // An unscannable series is the reader's to report; missing positions leave ITK's defaults.
  if (!scanner.Scan(names)) return std::optional<SliceStack>();
  Eigen::Vector3d row, col;
  if (!parse_orientation(scanner.GetValue(names.front().c_str(), iop), &row, &col))
    return std::optional<SliceStack>();
  SliceStack stack;
  stack.normal = row.cross(col).normalized();
  for (const auto& n : names) {
    bool okay = false;
    const Eigen::Vector3d p = parse_triplet(scanner.GetValue(n.c_str(), ipp), &okay);
    if (!okay) return std::optional<SliceStack>();
    stack.positions_mm.push_back(p);
  }
  const std::string where = series.files.front().parent_path().string();
  const auto& positions = stack.positions_mm;
  double min_gap = 1e300, max_gap = 0.0;
  bool tilted = false;
  for (std::size_t i = 1; i < positions.size(); ++i) {
    const Eigen::Vector3d d = positions[i] - positions[i - 1];
    const double along = d.dot(stack.normal);
    const double across = (d - along * stack.normal).norm();
    if (std::abs(along) < 1e-6) {
      return make_error(ErrorCode::kFormat, where,
                        "two slices share the same position (" + names[i] + ")",
                        "one slice per position along the slice normal");
    }
    tilted = tilted || across > 1e-3 * std::abs(along) + 1e-4;
    min_gap = std::min(min_gap, std::abs(along));
    max_gap = std::max(max_gap, std::abs(along));
  }
  if (max_gap > min_gap * 1.01 + 1e-4) {
    std::ostringstream m;
    m << std::setprecision(4) << "slice spacing varies from " << min_gap << " to " << max_gap
      << " mm (missing slices?)";
    return make_error(ErrorCode::kUnsupported, where, m.str(), "evenly spaced slices");
  }
  if (tilted) {
    const Eigen::Vector3d d = positions.back() - positions.front();
    const double along = d.dot(stack.normal);
    stack.tilt_deg = std::atan2((d - along * stack.normal).norm(), std::abs(along)) * 180.0 / M_PI;
  }
  return std::optional<SliceStack>(std::move(stack));
}

/// Bilinear interpolation in slice k of `v` at the fractional pixel (u, w); `pad` outside the
/// slice. A sample within 1e-6 pixel of the edge counts as on it, so whole-pixel shifts copy
/// every pixel.
float sample_in_slice(const Volume& v, std::int64_t k, double u, double w, float pad) {
  constexpr double kEdge = 1e-6;
  const std::int64_t nx = v.geometry.size[0], ny = v.geometry.size[1];
  if (u < -kEdge || w < -kEdge || u > nx - 1 + kEdge || w > ny - 1 + kEdge) return pad;
  u = std::clamp(u, 0.0, static_cast<double>(nx - 1));
  w = std::clamp(w, 0.0, static_cast<double>(ny - 1));
  const std::int64_t i0 = std::min(static_cast<std::int64_t>(u), std::max<std::int64_t>(nx - 2, 0));
  const std::int64_t j0 = std::min(static_cast<std::int64_t>(w), std::max<std::int64_t>(ny - 2, 0));
  const std::int64_t i1 = std::min(i0 + 1, nx - 1), j1 = std::min(j0 + 1, ny - 1);
  const double fu = u - static_cast<double>(i0), fw = w - static_cast<double>(j0);
  const double low = (1.0 - fu) * v.at(i0, j0, k) + fu * v.at(i1, j0, k);
  const double high = (1.0 - fu) * v.at(i0, j1, k) + fu * v.at(i1, j1, k);
  return static_cast<float>((1.0 - fw) * low + fw * high);
}

/// Gantry-tilt correction, as dcm2niix and 3D Slicer's acquisition geometry regularisation do
/// it. A tilted gantry's slices are each perpendicular to the slice normal but slid across
/// their plane by tan(tilt) × their height. The regular grid whose third axis is the normal
/// therefore has its slices in exactly the planes of the scanned ones: resampling onto it needs
/// no interpolation between slices, only each slice shifted back by its own in-plane offset
/// (bilinear, exact for whole-pixel shifts). A 3D resampling would only blur along the normal.
/// The grid covers the union of the slices' footprints, padded with the volume's minimum.
/// `tilted` is the stack as ITK read it: in-plane axes, spacing and first slice from the files.
Expected<Volume> detilt(const Volume& tilted, const SliceStack& stack, const ReadOptions& options,
                        const fs::path& where) {
  const Geometry& g = tilted.geometry;
  const Eigen::Vector3d row = g.direction.col(0), col = g.direction.col(1);
  const auto& p = stack.positions_mm;
  assert(static_cast<std::int64_t>(p.size()) == g.size[2] && p.size() >= 2);
  // Slice k's in-plane offset from the first slice, in pixels along i and j.
  std::vector<Eigen::Vector2d> shift_px;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  for (const auto& position : p) {
    const Eigen::Vector3d d_um = (position - p.front()) * kUmPerMm;
    shift_px.emplace_back(d_um.dot(row) / g.spacing_um[0], d_um.dot(col) / g.spacing_um[1]);
    lo = lo.cwiseMin(shift_px.back());
    hi = hi.cwiseMax(shift_px.back());
  }
  const auto widen = [](double px) { return static_cast<std::int64_t>(std::ceil(px - 1e-6)); };
  const double height_um = (p.back() - p.front()).dot(stack.normal) * kUmPerMm;
  Volume out;
  out.source_pixel_type = tilted.source_pixel_type;
  Geometry& o = out.geometry;
  o.size = {g.size[0] + widen(hi[0] - lo[0]), g.size[1] + widen(hi[1] - lo[1]), g.size[2]};
  o.spacing_um = {g.spacing_um[0], g.spacing_um[1],
                  std::abs(height_um) / static_cast<double>(g.size[2] - 1)};
  o.direction.col(0) = row;
  o.direction.col(1) = col;
  o.direction.col(2) = height_um < 0.0 ? Eigen::Vector3d(-stack.normal) : stack.normal;
  o.origin_um = g.origin_um + lo[0] * g.spacing_um[0] * row + lo[1] * g.spacing_um[1] * col;
  HeaderFacts facts;  // the wider grid, beside the stack read, is held to the budget too
  facts.size = {static_cast<std::uint64_t>(o.size[0]), static_cast<std::uint64_t>(o.size[1]),
                static_cast<std::uint64_t>(o.size[2])};
  facts.bytes_per_component = sizeof(float);
  if (auto r = check_memory_budget(facts, where, options); !r) return r.error();
  const float pad =
      tilted.values.empty() ? 0.0f : *std::min_element(tilted.values.begin(), tilted.values.end());
  out.values.resize(static_cast<std::size_t>(o.voxel_count()));
  for (std::int64_t k = 0; k < o.size[2]; ++k) {
    const Eigen::Vector2d from = lo - shift_px[static_cast<std::size_t>(k)];
    for (std::int64_t j = 0; j < o.size[1]; ++j) {
      for (std::int64_t i = 0; i < o.size[0]; ++i) {
        out.at(i, j, k) = sample_in_slice(tilted, k, static_cast<double>(i) + from[0],
                                          static_cast<double>(j) + from[1], pad);
      }
    }
  }
  return out;
}

/// Rows, Columns, BitsAllocated, SamplesPerPixel and NumberOfFrames of the series' first
/// slice, checked (GDCM's scanner reads only these tags), then the whole series held to the
/// memory budget before ITK allocates it.
Expected<void> check_dicom_header(const DicomSeries& series, const ReadOptions& options) {
  const gdcm::Tag rows(0x0028, 0x0010), columns(0x0028, 0x0011), bits(0x0028, 0x0100),
      samples(0x0028, 0x0002), frames(0x0028, 0x0008);
  gdcm::Scanner scanner;
  for (const auto& tag : {rows, columns, bits, samples, frames}) scanner.AddTag(tag);
  const std::string first = series.files.front().string();
  if (!scanner.Scan({first})) return ok();  // the reader reports an unreadable file
  const auto value = [&](const gdcm::Tag& tag, std::uint64_t fallback) -> std::uint64_t {
    const char* text = scanner.GetValue(first.c_str(), tag);
    if (text == nullptr) return fallback;
    std::string_view t(text);
    t = t.substr(0, t.find('\\'));  // the first of several values
    while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    return parse_count(t).value_or(0);
  };
  const std::uint64_t r = value(rows, 0), c = value(columns, 0), b = value(bits, 16),
                      spp = value(samples, 1), n = value(frames, 1);
  const auto refuse = [&](const char* field, std::uint64_t held, const char* expected) {
    return make_error(ErrorCode::kFormat, first,
                      std::string("DICOM ") + field + " is " + std::to_string(held), expected);
  };
  if (r == 0 || r > kMaxAxisVoxels) return refuse("Rows (0028,0010)", r, "1 to 2^20 rows");
  if (c == 0 || c > kMaxAxisVoxels) return refuse("Columns (0028,0011)", c, "1 to 2^20 columns");
  if (b != 8 && b != 16 && b != 32 && b != 64)
    return refuse("BitsAllocated (0028,0100)", b, "8, 16, 32 or 64");
  if (spp == 0 || spp > kMaxComponents)
    return refuse("SamplesPerPixel (0028,0002)", spp, "1 (a grey value per pixel)");
  if (n == 0 || n > kMaxAxisVoxels)
    return refuse("NumberOfFrames (0028,0008)", n, "1 to 2^20 frames");
  HeaderFacts facts;
  facts.size = {c, r, static_cast<std::uint64_t>(series.files.size()) * n};
  facts.components = spp;
  facts.bytes_per_component = b / 8;
  return check_memory_budget(facts, series.files.front().parent_path(), options);
}

}  // namespace

bool looks_like_dicom(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  in.seekg(128);
  in.read(magic, 4);
  if (in.gcount() == 4 && std::string(magic, 4) == "DICM") return true;
  auto io = itk::GDCMImageIO::New();
  return io->CanReadFile(file.c_str());
}

namespace {

/// Every file of `folder` with DICOM's "DICM" magic, walked before GDCM lists the series (GDCM
/// allocates whatever an element declares). Files without the magic are left to GDCM, which
/// skips what is not DICOM.
Expected<void> check_dicom_folder(const fs::path& folder) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    char magic[4] = {};
    in.seekg(128);
    in.read(magic, 4);
    if (in.gcount() != 4 || std::string(magic, 4) != "DICM") continue;
    if (auto r = check_dicom_elements(entry.path()); !r) return r.error();
  }
  return ok();
}

}  // namespace

Expected<DicomSeries> find_dicom_series(const fs::path& folder, const std::string& wanted_uid) {
  const std::string where = folder.string();
  if (auto r = check_dicom_folder(folder); !r) return r.error();
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetRecursive(false);
  std::vector<std::string> uids;
  try {
    names->SetDirectory(folder.string());
    uids = names->GetSeriesUIDs();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, where, "cannot scan for DICOM files: " + itk_message(e));
  }
  if (uids.empty()) {
    return make_error(ErrorCode::kFormat, where,
                      "the folder holds no DICOM series and no numbered TIFF slices",
                      "a DICOM series folder or a folder of .tif slices");
  }
  // With series details GDCM appends extra fields to the SeriesInstanceUID; match on the prefix.
  std::vector<std::string> matching;
  for (const auto& uid : uids) {
    if (wanted_uid.empty() || uid.rfind(wanted_uid, 0) == 0) matching.push_back(uid);
  }
  if (matching.empty()) {
    std::string list;
    for (const auto& uid : uids) list += (list.empty() ? "" : ", ") + uid;
    return make_error(ErrorCode::kNotFound, where, "no DICOM series matches '" + wanted_uid + "'",
                      "one of: " + list);
  }
  if (matching.size() > 1) {
    std::string list;
    for (const auto& uid : matching) {
      list += (list.empty() ? "" : "; ") + uid + " (" +
              std::to_string(names->GetFileNames(uid).size()) + " files)";
    }
    return make_error(ErrorCode::kInvalidArgument, where,
                      "the folder holds " + std::to_string(matching.size()) +
                          " DICOM series: " + list,
                      "--dicom-series UID to choose one");
  }
  DicomSeries series;
  series.uid = matching.front();
  for (const auto& f : names->GetFileNames(series.uid)) series.files.emplace_back(f);
  if (series.files.size() < 2) {
    return make_error(ErrorCode::kUnsupported, where,
                      "DICOM series " + series.uid + " has a single slice (a 2D image)",
                      "a 3D series of at least 2 slices");
  }
  return series;
}

Expected<Volume> read_dicom_series(const DicomSeries& series, const ReadOptions& options,
                                   Progress* progress) {
  if (auto r = check_dicom_header(series, options); !r) return r.error();
  auto stack = check_slice_geometry(series);
  if (!stack) return stack.error();
  using Reader = itk::ImageSeriesReader<itk_bridge::FloatImage>;
  auto io = itk::GDCMImageIO::New();
  auto reader = Reader::New();
  reader->SetImageIO(io);
  std::vector<std::string> names;
  for (const auto& f : series.files) names.push_back(f.string());
  reader->SetFileNames(names);
  try {
    reader->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, series.files.front().parent_path().string(),
                      "cannot read DICOM series " + series.uid + ": " + itk_message(e),
                      "readable DICOM slices of one size");
  }
  if (progress) progress->update(1.0);
  // GDCM applies RescaleSlope/Intercept when the output is float, so values are in HU for CT.
  Volume v = itk_bridge::from_itk(reader->GetOutput(), pixel_type_of(io->GetComponentType()),
                                  kUmPerMm);
  if (auto r = check_geometry(v.geometry, series.files.front().string()); !r) return r.error();
  if (!stack->has_value() || (*stack)->tilt_deg == 0.0) return v;
  const fs::path folder = series.files.front().parent_path();
  auto corrected = detilt(v, **stack, options, folder);
  if (!corrected) return corrected.error();
  if (progress != nullptr) {
    std::ostringstream m;
    m << std::fixed << std::setprecision(1) << "warning: " << folder.string() << ": gantry tilt of "
      << (*stack)->tilt_deg
      << " degrees (slices shifted across the slice plane): resampled onto a grid along the "
         "slice normal, each slice shifted back in its plane";
    progress->note(m.str());
  }
  return corrected;
}

namespace {

using DicomPixel = std::int16_t;  // CT convention: signed 16 bit
using DicomImage = itk::Image<DicomPixel, 3>;

/// The values as stored = value - intercept in int16, with the intercept that makes uint16-range
/// data fit.
struct StoredSlices {
  DicomImage::Pointer image;
  double intercept = 0.0;
};

Expected<StoredSlices> stored_values(const Volume& v, const fs::path& folder) {
  StoredSlices out;
  out.image = DicomImage::New();
  itk_bridge::apply_geometry(out.image.GetPointer(), v.geometry, 1.0 / kUmPerMm);
  out.image->Allocate();
  float lo = 0.0f, hi = 0.0f;
  if (!v.values.empty()) {
    const auto [mn, mx] = std::minmax_element(v.values.begin(), v.values.end());
    lo = *mn;
    hi = *mx;
  }
  out.intercept = (hi > 32767.0f || lo < -32768.0f) ? std::floor(lo) : 0.0;
  if (hi - out.intercept > 32767.0) {
    return make_error(ErrorCode::kInvalidArgument, folder.string(),
                      "grey values span more than 16 bits", "a range of at most 65535");
  }
  DicomPixel* stored = out.image->GetBufferPointer();
  for (std::size_t i = 0; i < v.values.size(); ++i) {
    stored[i] = static_cast<DicomPixel>(std::lround(v.values[i] - out.intercept));
  }
  return out;
}

/// DICOM decimal strings: 10 significant digits.
std::string decimal(double x) {
  std::ostringstream s;
  s << std::setprecision(10) << x;
  return s.str();
}

/// The CT header of every slice: one study, series and frame of reference; each slice's position,
/// and the grid's orientation, spacing and rescale intercept. A gantry tilt slides slice k
/// along the column direction by tan(tilt) × its height above the first slice, as a tilted
/// scanner places it, and is recorded in GantryDetectorTilt.
std::vector<itk::MetaDataDictionary> slice_headers(const Geometry& g, double intercept,
                                                   double gantry_tilt_deg) {
  gdcm::UIDGenerator uid;
  const std::string study = uid.Generate();
  const std::string series = uid.Generate();
  const std::string frame = uid.Generate();
  std::vector<itk::MetaDataDictionary> dicts(static_cast<std::size_t>(g.size[2]));
  const Eigen::Vector3d row = g.direction.col(0), col = g.direction.col(1);
  const Eigen::Vector3d normal = row.cross(col).normalized();
  const double slide = std::tan(gantry_tilt_deg * M_PI / 180.0);
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    auto& d = dicts[static_cast<std::size_t>(k)];
    const Eigen::Vector3d untilted = g.index_to_world({0.0, 0.0, static_cast<double>(k)});
    const double height_um = (untilted - g.origin_um).dot(normal);
    const Eigen::Vector3d p = (untilted + slide * height_um * col) / kUmPerMm;
    auto set = [&d](const char* tag, const std::string& value) {
      itk::EncapsulateMetaData<std::string>(d, tag, value);
    };
    set("0008|0016", "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
    set("0008|0018", uid.Generate());
    set("0008|0060", "CT");
    set("0028|0004", "MONOCHROME2");
    set("0008|0008", "DERIVED\\SECONDARY\\AXIAL");
    set("0010|0010", "Boodle^Phantom");
    set("0010|0020", "BOODLE");
    set("0020|000d", study);
    set("0020|000e", series);
    set("0020|0052", frame);
    set("0020|0013", std::to_string(k + 1));
    set("0020|0032", decimal(p[0]) + "\\" + decimal(p[1]) + "\\" + decimal(p[2]));
    set("0020|0037", decimal(row[0]) + "\\" + decimal(row[1]) + "\\" + decimal(row[2]) + "\\" +
                         decimal(col[0]) + "\\" + decimal(col[1]) + "\\" + decimal(col[2]));
    // PixelSpacing is row spacing (between rows, along j) then column spacing (along i).
    set("0028|0030",
        decimal(g.spacing_um[1] / kUmPerMm) + "\\" + decimal(g.spacing_um[0] / kUmPerMm));
    set("0018|0050", decimal(g.spacing_um[2] / kUmPerMm));
    set("0018|0088", decimal(g.spacing_um[2] / kUmPerMm));
    set("0028|1052", decimal(intercept));
    set("0028|1053", "1");
    if (gantry_tilt_deg != 0.0) set("0018|1120", decimal(gantry_tilt_deg));
  }
  return dicts;
}

}  // namespace

Expected<void> write_dicom_series(const Volume& v, const fs::path& folder,
                                  const WriteOptions& options) {
  if (!(std::abs(options.gantry_tilt_deg) < kMaxGantryTiltDeg)) {
    return make_error(ErrorCode::kInvalidArgument, folder.string(),
                      "gantry tilt of " + decimal(options.gantry_tilt_deg) + " degrees",
                      "a tilt between -" + decimal(kMaxGantryTiltDeg) + " and " +
                          decimal(kMaxGantryTiltDeg) + " degrees");
  }
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) {
    return make_error(ErrorCode::kIo, folder.string(), "cannot create folder: " + ec.message());
  }
  // The stored type is always int16 (CT convention), whatever options.pixel_type says.
  auto stored = stored_values(v, folder);
  if (!stored) return stored.error();
  auto dicts = slice_headers(v.geometry, stored->intercept, options.gantry_tilt_deg);
  std::vector<itk::MetaDataDictionary*> dict_ptrs;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < dicts.size(); ++k) {
    dict_ptrs.push_back(&dicts[k]);
    std::ostringstream name;
    name << "slice" << std::setw(4) << std::setfill('0') << k << ".dcm";
    names.push_back((folder / name.str()).string());
  }
  auto io = itk::GDCMImageIO::New();
  io->KeepOriginalUIDOn();
  auto writer = itk::ImageSeriesWriter<DicomImage, itk::Image<DicomPixel, 2>>::New();
  writer->SetInput(stored->image);
  writer->SetImageIO(io);
  writer->SetFileNames(names);
  writer->SetMetaDataDictionaryArray(&dict_ptrs);
  try {
    writer->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kIo, folder.string(),
                      "cannot write the DICOM series: " + itk_message(e));
  }
  return ok();
}

}  // namespace boodle::volume::detail
