#pragma once
// Reads a LAMMPS data file of spheres (atom_style sphere) as an initial bed, so that our DEM runs
// on exactly the bed LAMMPS and LIGGGHTS run on (bench/peers). The reverse of
// `fluidbed export --lammps`.
//
// What is read: the box (xlo xhi, ylo yhi, zlo zhi; a tilted box is refused), the "Atoms" section
// in the sphere layout
//   id type diameter density x y z [ix iy iz]                                     (SI units)
// and, if present, the "Velocities" section
//   id vx vy vz wx wy wz
// Comments (# ...) and blank lines are skipped; other sections (Masses, pair coefficients, ...)
// are skipped whole. Atoms come back sorted by id, so the bed does not depend on how many ranks
// wrote the file. Every defect (unreadable file, missing or short section, a diameter or density
// <= 0, a velocity for an unknown id, a count different from the header's) is a ConfigError
// naming `key`, the file and the line.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fb::dem {

struct LammpsSphere {
    std::int64_t id = 0;
    int type = 1;
    double diameter = 0;                 // [m]
    double density = 0;                  // [kg/m^3]
    std::array<double, 3> x{};           // [m]
    std::array<double, 3> v{};           // [m/s] (0 without a Velocities section)
    std::array<double, 3> omega{};       // [rad/s]
};

struct LammpsData {
    std::array<double, 3> lo{}, hi{};    // box [m]
    std::vector<LammpsSphere> atoms;     // sorted by id
    bool has_velocities = false;
};

[[nodiscard]] LammpsData read_lammps_data(const std::string& path, const std::string& key);

} // namespace fb::dem
