#pragma once
// Binary, versioned checkpoints of the complete world: every column of every entity set, every
// checkpointable resource (contact history, boundary schedules, RNG state), the clock, the scenario
// name and its resolved parameters.
//
// Layout (little-endian):
//   "FLBDCKPT" | u32 format version | str scenario | str params (TOML) | i64 step | f64 time
//   u32 sets   { u8 kind | u64 size | u32 columns { str name | u32 rank | u32 bytes | data } }
//              (data: component 0 of every entity, then component 1, ...)
//   u32 resources { str name | u64 bytes | blob }
//   u64 FNV-1a of everything above | "END."
// Written to a temporary file, flushed to disk and renamed, so a crash never leaves a partial file
// under the final name. A foreign version, a wrong scenario, a missing field or a truncated or
// corrupted file is refused with a CheckpointError that says which.
#include "engine/world.hpp"

#include <cstdint>
#include <string>

namespace fb {

// Version 3: the contact force and torque are one particle column, contact_load (6 components,
// interleaved in memory; on file, as every column, one component after the other). Version 2
// kept them in two, contact_force and contact_torque (the walls' included); version 1 kept the
// wall contacts in columns of their own besides, wall_force and wall_torque. Both are still
// read: the old columns go into the components of contact_load (format 1's walls added in, the
// sum contact + wall per component that the contact pass forms), so a run continued from one
// starts from the forces that build left.
inline constexpr std::uint32_t checkpoint_format_version = 3;
inline constexpr std::uint32_t checkpoint_oldest_readable_version = 1;

struct CheckpointHeader {
    std::uint32_t version = 0;
    std::string scenario;
    std::string params_toml;
    std::int64_t step = 0;
    double time = 0.0;
};

void write_checkpoint(const std::string& path, World& world, const CheckpointHeader& h);

// Reads only the header (after verifying the whole file's integrity).
[[nodiscard]] CheckpointHeader read_checkpoint_header(const std::string& path);

// Loads into a world built by the same scenario: sets are resized, columns and resources replaced.
CheckpointHeader read_checkpoint(const std::string& path, World& world);

} // namespace fb
