#!/usr/bin/env python3
"""Writes the small synthetic seeds of the volume, store and experiment fuzz targets into
tests/fuzz/corpus/<target>/ (the scene and landmark seeds are hand-written files). Run from the
repository root; the output is committed, so run it again only to change the seeds.

The DICOM seed is not written here: it is a two-slice series from the phantom writer
(`boodle phantom --size 4 --format dicom`), joined by the volume_read target's "@@DATA@@"
marker (see tests/fuzz/fuzz_files.hpp)."""
import gzip
import json
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)))
MARK = b"\n@@DATA@@\n"


def put(target, name, data):
    os.makedirs(os.path.join(ROOT, target), exist_ok=True)
    with open(os.path.join(ROOT, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def voxels_u8(n):
    return bytes((7 * i) % 251 for i in range(n))


def nrrd(encoding="raw", extra="", sizes="3 2 2", ty="uchar", body=None):
    head = f"NRRD0004\ntype: {ty}\ndimension: 3\nsizes: {sizes}\n{extra}encoding: {encoding}\n\n"
    data = body if body is not None else voxels_u8(12)
    if encoding == "gzip":
        data = gzip.compress(data, mtime=0)
    return head.encode() + data


def meta(local=True, compressed=False, extra=""):
    data = voxels_u8(12)
    head = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
            f"{extra}ElementSpacing = 1 1 2\nDimSize = 3 2 2\nElementType = MET_UCHAR\n")
    if compressed:
        import zlib
        data = zlib.compress(data)
        head = head.replace("ElementSpacing", f"CompressedData = True\nCompressedDataSize = {len(data)}\nElementSpacing")
    if local:
        return (head + "ElementDataFile = LOCAL\n").encode() + data
    return (head + "ElementDataFile = fuzz.raw\n").encode() + MARK + data


def nifti1(datatype=2, bitpix=8, dims=(3, 3, 2, 2)):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    d = [dims[0]] + list(dims[1:]) + [1] * (7 - len(dims[1:]))
    struct.pack_into("<8h", h, 40, *d)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1.0, 0.5, 0.5, 1.0, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)  # vox_offset
    struct.pack_into("<ff", h, 112, 1.0, 0.0)  # scl_slope, scl_inter
    h[123] = 2  # xyzt_units: mm
    struct.pack_into("<hh", h, 252, 0, 1)  # qform_code 0, sform_code 1
    struct.pack_into("<4f", h, 280, 0.5, 0, 0, 0)
    struct.pack_into("<4f", h, 296, 0, 0.5, 0, 0)
    struct.pack_into("<4f", h, 312, 0, 0, 1.0, 0)
    h[344:348] = b"n+1\0"
    n = dims[1] * dims[2] * dims[3]
    return bytes(h) + b"\0" * 4 + voxels_u8(n * bitpix // 8)


def nifti2():
    h = bytearray(540)
    struct.pack_into("<i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    struct.pack_into("<hh", h, 12, 2, 8)  # datatype uint8, bitpix
    struct.pack_into("<8q", h, 16, 3, 3, 2, 2, 1, 1, 1, 1)
    struct.pack_into("<8d", h, 104, 1.0, 0.5, 0.5, 1.0, 1, 1, 1, 1)
    struct.pack_into("<q", h, 168, 544)  # vox_offset
    struct.pack_into("<dd", h, 176, 1.0, 0.0)
    struct.pack_into("<ii", h, 344, 0, 1)  # qform, sform
    struct.pack_into("<4d", h, 400, 0.5, 0, 0, 0)
    struct.pack_into("<4d", h, 432, 0, 0.5, 0, 0)
    struct.pack_into("<4d", h, 464, 0, 0, 1.0, 0)
    struct.pack_into("<i", h, 500, 2)  # xyzt_units
    return bytes(h) + b"\0" * 4 + voxels_u8(12)


def tiff(pages=2, w=3, h=2):
    """A little-endian baseline TIFF stack: uint8, one strip per page, an ImageJ description."""
    desc = f"ImageJ=1.53t\nimages={pages}\nslices={pages}\nunit=micron\nspacing=2.0\n\0".encode()
    out = bytearray(b"II*\0" + struct.pack("<I", 0))
    offsets = []
    for p in range(pages):
        pixels = voxels_u8(w * h)
        data_at = len(out)
        out += pixels
        desc_at = len(out)
        out += desc
        if len(out) % 2:
            out += b"\0"
        res_at = len(out)
        out += struct.pack("<II", 1, 2)  # 0.5 pixels per micron
        tags = [(256, 3, 1, w), (257, 3, 1, h), (258, 3, 1, 8), (259, 3, 1, 1), (262, 3, 1, 1),
                (270, 2, len(desc), desc_at), (273, 4, 1, data_at), (277, 3, 1, 1),
                (278, 3, 1, h), (279, 4, 1, w * h), (282, 5, 1, res_at), (283, 5, 1, res_at),
                (296, 3, 1, 1)]
        offsets.append(len(out))
        out += struct.pack("<H", len(tags))
        for tag, ty, count, value in tags:
            if ty == 3 and count == 1:
                out += struct.pack("<HHIHH", tag, ty, count, value, 0)
            else:
                out += struct.pack("<HHII", tag, ty, count, value)
        out += struct.pack("<I", 0)
    struct.pack_into("<I", out, 4, offsets[0])
    for a, b in zip(offsets, offsets[1:]):  # chain the IFDs
        n = struct.unpack_from("<H", out, a)[0]
        struct.pack_into("<I", out, a + 2 + 12 * n, b)
    return bytes(out)


def volume_seeds():
    for target in ("volume_header", "volume_read"):
        put(target, "raw.nrrd", nrrd(extra="spacings: 0.5 0.5 1\n"))
        put(target, "gzip.nrrd", nrrd("gzip", "space: left-posterior-superior\n"
                                      "space directions: (0.5,0,0) (0,0.5,0) (0,0,1)\n"
                                      "space origin: (1,2,3)\n"))
        put(target, "ascii.nrrd", nrrd("ascii", "spacings: 1 1 1\n", ty="short",
                                       body=b" ".join(str(i - 6).encode() for i in range(12))))
        put(target, "components.nrrd", nrrd(sizes="2 3 2 2", extra="kinds: vector domain domain domain\n",
                                             body=voxels_u8(24)).replace(b"dimension: 3", b"dimension: 4"))
        put(target, "detached.nhdr", b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 3 2 2\n"
            b"spacings: 1 1 1\nencoding: raw\ndata file: fuzz.raw\n" + MARK + voxels_u8(12))
        put(target, "local.mha", meta())
        put(target, "compressed.mha", meta(compressed=True, extra="TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 1 2 3\n"))
        put(target, "detached.mhd", meta(local=False))
        put(target, "uint8.nii", nifti1())
        put(target, "int16.nii", nifti1(datatype=4, bitpix=16))
        put(target, "float.nii", nifti1(datatype=16, bitpix=32))
        put(target, "gzip.nii.gz", gzip.compress(nifti1(), mtime=0))
        put(target, "nifti2.nii", nifti2())
    put("volume_read", "stack.tif", tiff())
    put("volume_read", "single.tif", tiff(pages=1, w=4, h=4))


def selection_columns(voxels, sources, source_voxels, count=None):
    packed = b"".join(struct.pack("<I", v) for v in voxels)
    src = json.dumps(sources).encode()
    sv = b"".join(struct.pack("<I", v) for v in source_voxels)
    n = len(voxels) if count is None else count
    return struct.pack("<qI", n, len(packed)) + packed + struct.pack("<I", len(src)) + src + sv


def store_seeds():
    put("store", "selection.bin", selection_columns(
        [1, 2, 5, 9], [{"landmark_id": 3, "label": "nasion", "count": 2},
                       {"landmark_id": 0, "label": "", "count": 3}], [1, 2, 2, 5, 9]))
    put("store", "selection-empty.bin", selection_columns([], [], []))
    put("store", "landmark-set.json", json.dumps({
        "name": "anatomy", "next_id": 4, "landmarks": [
            {"id": 1, "label": "nasion", "kind": "point", "points_um": [[1, 2, 3]], "visible": True,
             "description": "tip"},
            {"id": 3, "label": "rim", "kind": "closed_curve",
             "points_um": [[0, 0, 0], [1, 0, 0], [1, 1, 0]], "visible": False}]}))
    put("store", "spec-sphere.json", json.dumps({"mode": "sphere", "radius_um": 20, "landmarks": [1, 3],
                                                 "curve_step_um": 5}))
    put("store", "spec-union.json", json.dumps({"mode": "union", "of": [
        {"mode": "knn", "k": 8, "landmarks": [1]},
        {"mode": "polygon", "pins_um": [[0, 0, 0], [10, 0, 0], [0, 10, 0]], "view_dir": [0, 0, 1],
         "depth_um": [None, 40], "slice_thickness_um": 4},
        {"mode": "polygon", "landmark": 3}]}))
    put("store", "labels.nrrd", nrrd(extra="spacings: 0.5 0.5 1\n"))
    put("store", "labels-gzip.nrrd", nrrd("gzip", "spacings: 1 1 1\n"))
    put("store", "mesh-ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
        "property float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n4 0 1 3 2\n")
    verts = b"".join(struct.pack("<3f", *v) for v in [(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    put("store", "mesh-binary.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
        b"property float x\nproperty float y\nproperty float z\nelement face 1\n"
        b"property list uchar uint vertex_indices\nend_header\n" + verts +
        struct.pack("<B3I", 3, 0, 1, 2))


if __name__ == "__main__":
    volume_seeds()
    store_seeds()
