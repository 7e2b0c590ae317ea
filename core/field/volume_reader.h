// Reading scalar volumes: headerless raw voxels and NRRD.
//
// Both readers take streams only; a detached NRRD data file is opened through
// a callback, so core/ never opens a file by name.
//
// Raw volumes: prod(dims) samples of one type, x fastest (scalar_field.h),
// nothing before or after. The stream may be gzip-compressed: when it starts
// with the gzip magic 1f 8b followed by the deflate method byte 08 it is
// inflated with zlib in pieces (concatenated gzip members are read as one
// stream). A raw uint8 volume whose first bytes happen to be 1f 8b 08 is
// therefore taken as gzip; give such a volume a NRRD header with
// "encoding: raw" instead.
//
// NRRD (http://teem.sourceforge.net/nrrd/format.html), versions NRRD0001 to
// NRRD0005. We parse the header ourselves rather than use Teem (Debian's
// libteem-dev): Teem's nrrdLoad/nrrdRead open the header and the detached
// data file by path, which conflicts with "core reads only streams", and it
// would add a large dependency for the handful of fields we need.
// Supported:
//   type:      uchar, unsigned char, uint8, uint8_t;
//              ushort, unsigned short, unsigned short int, uint16, uint16_t;
//              float. Other NRRD types are rejected by name.
//   dimension: in [kMinDim, kMaxDim]; sizes: one per axis, fastest first.
//   endian:    little or big (required for ushort and float).
//   encoding:  raw; gzip or gz. (ascii/text/txt, hex, bzip2/bz2 rejected.)
//   data file / datafile: a single detached file (LIST and multi-file
//              formats rejected); without it the data follow the header's
//              blank line in the same stream (an attached .nrrd).
//   line skip: lines skipped at the start of the data file (before
//              decompression); byte skip: bytes skipped after decompression
//              (>= 0; -1, "data at the end", is rejected).
//   ignored (geometry and labels, no effect on the samples): content,
//              spacings, space, space dimension, space directions, space
//              origin, space units, axis mins, axis maxs, centers,
//              centerings, kinds, labels, units, thicknesses, min, max,
//              old min, old max, sample units, measurement frame, number,
//              and "key:=value" pairs. Lines starting with '#' are comments.
// Any other field is rejected by name. Field names are case-insensitive.
//
// Errors. INVALID_ARGUMENT with one line "SOURCE: what is wrong" (header
// problems: "SOURCE:LINE: what"), where SOURCE is the data's name (for a
// detached file, the name given in "data file"): the dimensions (count,
// a side of zero or above kMaxVolumeSide, more than kMaxVolumeSamples
// samples); a byte count different from the dimensions' ("expected E
// bytes (64x64x64 uint8), got G"); corrupt or truncated gzip data; NaN or
// infinite float samples (naming the sample's index and coordinates);
// unknown or unsupported types, encodings and fields. DATA_LOSS when a
// stream fails; the callback's own error is passed on with the name added.
#ifndef DIAMESH_CORE_FIELD_VOLUME_READER_H_
#define DIAMESH_CORE_FIELD_VOLUME_READER_H_

#include <cstdint>
#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/field/scalar_field.h"

namespace diamesh {

enum class SampleType { kUint8, kUint16, kFloat32 };
enum class Endian { kLittle, kBig };

// "uint8", "uint16", "float32".
std::optional<SampleType> ParseSampleType(std::string_view name);
std::string_view SampleTypeName(SampleType type);
int SampleBytes(SampleType type);
// "little", "big".
std::optional<Endian> ParseEndian(std::string_view name);

struct RawVolumeSpec {
  std::vector<int64_t> dims;  // samples per axis, x first; d of them
  SampleType type = SampleType::kUint8;
  Endian endian = Endian::kLittle;  // ignored for uint8
};

// The spec encoded in a file name in the style of /work/shared/data:
// "NAME_XxYxZ_TYPE.raw" (or .raw.gz), TYPE one of uint8, uint16 (= uint16le),
// uint16le, uint16be, float32 (= float32le), float32le, float32be; any
// directory part is ignored. nullopt when the name does not follow it.
std::optional<RawVolumeSpec> RawVolumeSpecFromName(std::string_view file_name);

// [in] is: read to its end. [in] source_name: names the input in messages.
// [in] spec: dims.size() in [kMinDim, kMaxDim].
// Returns the samples as floats (uint8/uint16 values converted exactly).
absl::StatusOr<ScalarField> ReadRawVolume(std::istream& is,
                                          std::string_view source_name,
                                          const RawVolumeSpec& spec);

// Opens a detached NRRD data file by the name written in the header (the
// caller resolves a relative name, normally against the header's directory).
using OpenDetachedFn =
    std::function<absl::StatusOr<std::unique_ptr<std::istream>>(std::string)>;

// [in] header: a .nrrd (header, blank line, data) or a .nhdr (header only,
// with "data file"); read up to the end of the data. [in] source_name: names
// the header in messages. [in] open_detached: called once for a detached
// data file; may be empty when the caller only accepts attached data.
absl::StatusOr<ScalarField> ReadNrrd(std::istream& header,
                                     std::string_view source_name,
                                     const OpenDetachedFn& open_detached);

}  // namespace diamesh

#endif  // DIAMESH_CORE_FIELD_VOLUME_READER_H_
