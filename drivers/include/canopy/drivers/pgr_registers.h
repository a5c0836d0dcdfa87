// Point Grey (PGR) Bumblebee2 control registers used by Canopy, as offsets
// from the IIDC command register base (platform-notes.md). Shared by the
// driver and the simulated camera so both agree on every bit.
#pragma once

#include <cstdint>

namespace canopy::drivers::pgr {

// PAN in Format7 mode 3: which sensor's byte comes first in each RAW16 pixel.
inline constexpr uint64_t kImageOrder = 0x884;
inline constexpr uint32_t kImageOrderRightFirst = 0;  // "from the camera looking out"
inline constexpr uint32_t kImageOrderLeftFirst = 1;
// Mask of the value bits of the PAN register (the high bits are presence flags).
inline constexpr uint32_t kImageOrderValueMask = 0xFFF;

// IMAGE_DATA_FORMAT: byte order of 16-bit data. 0x80000001 = as documented
// for the BB2 (even byte first, no swap); 0x80000000 swaps the two bytes of
// each pixel, i.e. exchanges the sensors. Confirm on hardware.
inline constexpr uint64_t kImageDataFormat = 0x1048;
inline constexpr uint32_t kByteOrderNative = 0x80000001;
inline constexpr uint32_t kByteOrderSwapped = 0x80000000;

// BAYER_TILE_MAPPING, ASCII: "RGGB", "GBRG", "GRBG", "BGGR" or "YYYY" (mono).
inline constexpr uint64_t kBayerTileMapping = 0x1040;
inline constexpr uint32_t kBayerTileMono = 0x59595959;

// FRAME_INFO: bit 31 presence (read-only); enable bits select what is
// embedded in the first pixels. Canopy embeds timestamp then frame counter
// (bumblebee_raw.h's 8-byte header).
inline constexpr uint64_t kFrameInfo = 0x12F8;
inline constexpr uint32_t kFrameInfoPresent = 0x80000000;
inline constexpr uint32_t kFrameInfoTimestamp = 0x1;
inline constexpr uint32_t kFrameInfoCounter = 0x40;
inline constexpr uint32_t kFrameInfoEnableMask = 0x3FF;

inline constexpr uint64_t kSerialNumber = 0x1F20;

// SENSOR_BOARD_INFO low nibble: 0xA colour 640x480, 0xB mono 640x480,
// 0xC colour 1024x768, 0xD mono 1024x768.
inline constexpr uint64_t kSensorBoardInfo = 0x1F28;
inline constexpr uint32_t kSensorBoardMask = 0xF;
inline constexpr uint32_t kBoardColour640 = 0xA;
inline constexpr uint32_t kBoardMono640 = 0xB;
inline constexpr uint32_t kBoardColour1024 = 0xC;
inline constexpr uint32_t kBoardMono1024 = 0xD;

// IEEE-1394 isochronous cycles per second (Format7 rate = packet bytes * this / frame bytes).
inline constexpr double kIsoPacketsPerS = 8000.0;
// Isochronous payload one channel may carry per 125 us cycle at S400 (IEEE
// 1394a): the largest Format7 packet the bus allows the BB2.
inline constexpr uint32_t kS400MaxIsoBytesPerCycle = 4096;

}  // namespace canopy::drivers::pgr
