// Map file of the loop closer (little-endian, versioned, checksummed):
//   "DKVMAP\0\1" | u32 version | u64 payload bytes | u64 FNV-1a-64 of the payload | payload
//   payload: u32 descriptor bits | u64 keyframes | per keyframe: i64 t | 7 f64 odometry pose |
//     7 f64 map pose | u32 points | per point: 2 f64 uv | 2 f64 xy | u8 has 3D | 3 f64 p_B |
//     bits/64 u64 descriptor | u64 edges | per edge: i32 i | i32 j | u8 loop | 7 f64 T_i_j
//   (poses as [tx ty tz qx qy qz qw]). The BoW database is rebuilt from the descriptors.
#pragma once
#include <string>

#include "loop/loop_closer.h"

namespace dkvins::loop {

inline constexpr std::uint32_t kMapFileVersion = 1;

std::string SerializeMap(const MapData& map);
// DataError "<what>: ..." for bad magic, version, truncation, checksum or content.
MapData DeserializeMap(const std::string& bytes, const std::string& what);
void SaveMap(const MapData& map, const std::string& path);  // atomic (temporary + rename)
MapData LoadMap(const std::string& path);

}  // namespace dkvins::loop
