#pragma once
// Conversions between boodle::volume types and ITK images. Internal to the library (volume,
// preprocess). Inside Boodle, ITK image spacing and origin are in µm; only file readers and
// writers convert from and to the mm that files store.

#include <itkImage.h>
#include <itkImportImageFilter.h>

#include <algorithm>

#include "boodle/volume/volume.hpp"

namespace boodle::volume::itk_bridge {

using FloatImage = itk::Image<float, 3>;
using LabelImage = itk::Image<unsigned char, 3>;

template <class TImage>
void apply_geometry(TImage* image, const Geometry& g, double length_scale = 1.0) {
  typename TImage::RegionType region;
  typename TImage::SizeType size;
  for (unsigned d = 0; d < 3; ++d) size[d] = static_cast<itk::SizeValueType>(g.size[d]);
  region.SetSize(size);
  image->SetRegions(region);
  typename TImage::SpacingType spacing;
  typename TImage::PointType origin;
  typename TImage::DirectionType direction;
  for (unsigned d = 0; d < 3; ++d) {
    spacing[d] = g.spacing_um[d] * length_scale;
    origin[d] = g.origin_um[d] * length_scale;
    for (unsigned e = 0; e < 3; ++e) direction[d][e] = g.direction(d, e);
  }
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
}

template <class TImage>
Geometry geometry_of(const TImage* image, double length_scale = 1.0) {
  Geometry g;
  const auto region = image->GetLargestPossibleRegion();
  for (unsigned d = 0; d < 3; ++d) {
    g.size[d] = static_cast<std::int64_t>(region.GetSize()[d]);
    g.spacing_um[d] = image->GetSpacing()[d] * length_scale;
    g.origin_um[d] = image->GetOrigin()[d] * length_scale;
    for (unsigned e = 0; e < 3; ++e) g.direction(d, e) = image->GetDirection()[d][e];
  }
  return g;
}

/// A new ITK image on `geometry` holding a copy of `values` (one per voxel, i fastest).
template <class Image, class Values>
typename Image::Pointer image_of(const Geometry& geometry, const Values& values,
                                 double length_scale) {
  auto image = Image::New();
  apply_geometry(image.GetPointer(), geometry, length_scale);
  image->Allocate();
  std::copy(values.begin(), values.end(), image->GetBufferPointer());
  return image;
}

/// Copies grey values into a new ITK float image (µm geometry unless length_scale says otherwise).
inline FloatImage::Pointer to_itk(const Volume& v, double length_scale = 1.0) {
  return image_of<FloatImage>(v.geometry, v.values, length_scale);
}

inline LabelImage::Pointer to_itk(const LabelVolume& v, double length_scale = 1.0) {
  return image_of<LabelImage>(v.geometry, v.labels, length_scale);
}

inline Volume from_itk(const FloatImage* image, PixelType source, double length_scale = 1.0) {
  Volume v;
  v.geometry = geometry_of(image, length_scale);
  v.source_pixel_type = source;
  const auto n = static_cast<std::size_t>(v.geometry.voxel_count());
  v.values.assign(image->GetBufferPointer(), image->GetBufferPointer() + n);
  return v;
}

inline LabelVolume from_itk(const LabelImage* image, double length_scale = 1.0) {
  LabelVolume v;
  v.geometry = geometry_of(image, length_scale);
  const auto n = static_cast<std::size_t>(v.geometry.voxel_count());
  v.labels.assign(image->GetBufferPointer(), image->GetBufferPointer() + n);
  return v;
}

}  // namespace boodle::volume::itk_bridge
