#include "engine/io/vtk.hpp"

#include "components/particle_fields.hpp"
#include "engine/errors.hpp"

#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace fb {

namespace {
// Legacy VTK binary is big-endian.
template <class T>
T to_big(T v) {
    if constexpr (std::endian::native == std::endian::little) {
        unsigned char b[sizeof(T)];
        std::memcpy(b, &v, sizeof v);
        for (std::size_t i = 0; i < sizeof(T) / 2; ++i)
            std::swap(b[i], b[sizeof(T) - 1 - i]);
        std::memcpy(&v, b, sizeof v);
    }
    return v;
}

// Writes components first..first + rank - 1 of column c (any arithmetic type) as big-endian
// doubles or ints, under `name`.
void write_part(
    std::ofstream& out, ColumnBase& c, std::size_t n, std::string_view name, int first, int rank) {
    const bool vec = rank == 3;
    if (c.is_floating()) {
        out << (vec ? "VECTORS " : "SCALARS ") << name << " double" << (vec ? "" : " 1") << '\n';
    } else {
        if (vec)
            return;
        out << "SCALARS " << name << " double 1\n";
    }
    if (!vec)
        out << "LOOKUP_TABLE default\n";
    const auto stride = static_cast<std::size_t>(c.stride());
    std::vector<double> buf(n * static_cast<std::size_t>(rank));
    for (int k = 0; k < rank; ++k) {
        const void* p = c.data(first + k);
        for (std::size_t ii = 0; ii < n; ++ii) {
            const std::size_t i = stride * ii;
            double v = 0;
            switch (c.value_bytes()) {
            case 8:
                if (c.is_floating())
                    v = static_cast<const double*>(p)[i];
                else
                    v = static_cast<double>(static_cast<const std::uint64_t*>(p)[i]);
                break;
            case 4:
                if (c.is_floating())
                    v = static_cast<const float*>(p)[i];
                else
                    v = static_cast<double>(static_cast<const std::uint32_t*>(p)[i]);
                break;
            case 1: v = static_cast<const std::uint8_t*>(p)[i]; break;
            default: break;
            }
            buf[ii * rank + k] = to_big(v);
        }
    }
    out.write(reinterpret_cast<const char*>(buf.data()),
              static_cast<std::streamsize>(buf.size() * sizeof(double)));
    out << '\n';
}

// Scalars and vectors as they are; a load (rank 6, named <x>_load: a force, then a torque,
// components/particle_fields.hpp) as the vectors <x>_force and <x>_torque.
void write_column(std::ofstream& out, ColumnBase& c, std::size_t n) {
    const int rank = c.rank();
    const std::string_view name = c.name();
    constexpr std::string_view load = "_load";
    if (rank == 6 && name.size() > load.size() && name.ends_with(load)) {
        const std::string base(name.substr(0, name.size() - load.size()));
        write_part(out, c, n, base + "_force", 0, 3);
        write_part(out, c, n, base + "_torque", 3, 3);
    } else if (rank == 1 || rank == 3) {
        write_part(out, c, n, name, 0, rank);
    }
}

std::ofstream open(const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    if (!out)
        throw ConfigError("--out", path, "a writable directory");
    return out;
}
} // namespace

void write_particles_vtk(const std::string& path, World& world, double time) {
    EntitySet& p = world.particles();
    auto out = open(path);
    const std::size_t n = p.size();
    out << "# vtk DataFile Version 3.0\nfluidbed particles t=" << time << "\nBINARY\n"
        << "DATASET POLYDATA\nPOINTS " << n << " double\n";
    auto x = p.cspan<particle::Position>();
    std::vector<double> pts(3 * n);
    for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k)
            pts[3 * i + k] = to_big(x(i, k));
    out.write(reinterpret_cast<const char*>(pts.data()),
              static_cast<std::streamsize>(pts.size() * sizeof(double)));
    out << "\nVERTICES " << n << ' ' << 2 * n << '\n';
    std::vector<std::int32_t> verts(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
        verts[2 * i] = to_big<std::int32_t>(1);
        verts[2 * i + 1] = to_big(static_cast<std::int32_t>(i));
    }
    out.write(reinterpret_cast<const char*>(verts.data()),
              static_cast<std::streamsize>(verts.size() * sizeof(std::int32_t)));
    out << "\nPOINT_DATA " << n << '\n';
    p.for_each_column([&](ColumnBase& c) {
        if (c.name() != particle::Position::name)
            write_column(out, c, n);
    });
}

void write_cells_vtk(const std::string& path, World& world, const Grid& g, double time) {
    EntitySet& c = world.cells();
    auto out = open(path);
    out << "# vtk DataFile Version 3.0\nfluidbed cells t=" << time << "\nBINARY\n"
        << "DATASET STRUCTURED_POINTS\nDIMENSIONS " << g.n[0] + 1 << ' ' << g.n[1] + 1 << ' '
        << g.n[2] + 1 << "\nORIGIN " << g.lo[0] << ' ' << g.lo[1] << ' ' << g.lo[2]
        << "\nSPACING " << g.h[0] << ' ' << g.h[1] << ' ' << g.h[2] << "\nCELL_DATA " << c.size()
        << '\n';
    c.for_each_column([&](ColumnBase& col) { write_column(out, col, c.size()); });
}

} // namespace fb
