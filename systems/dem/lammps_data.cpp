#include "systems/dem/lammps_data.hpp"

#include "engine/errors.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <string_view>
#include <unordered_map>

namespace fb::dem {

namespace {

std::vector<std::string_view> words(std::string_view s) {
    std::vector<std::string_view> w;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r'))
            ++i;
        const std::size_t b = i;
        while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
            ++i;
        if (i > b)
            w.push_back(s.substr(b, i - b));
    }
    return w;
}

template <class T>
bool parse(std::string_view s, T& out) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool numeric(std::string_view s) {
    return !s.empty() && (s[0] == '-' || s[0] == '+' || s[0] == '.' || (s[0] >= '0' && s[0] <= '9'));
}

} // namespace

LammpsData read_lammps_data(const std::string& path, const std::string& key) {
    std::ifstream in(path);
    if (!in)
        throw ConfigError(key, path, "a readable LAMMPS data file (atom_style sphere)");
    std::size_t line_no = 0;
    auto fail = [&](const std::string& what) -> ConfigError {
        return ConfigError(key, path,
                           "a LAMMPS data file of spheres (line " + std::to_string(line_no) +
                               ": " + what + ")");
    };
    LammpsData d;
    std::int64_t n_atoms = -1;
    std::array<bool, 3> have_box{};
    enum class Sec { header, atoms, velocities, other } sec = Sec::header;
    std::unordered_map<std::int64_t, std::size_t> by_id;
    std::size_t n_vel = 0;
    std::string line;
    std::getline(in, line); // the first line is a title
    ++line_no;
    while (std::getline(in, line)) {
        ++line_no;
        std::string_view s(line);
        std::string_view comment;
        if (const auto h = s.find('#'); h != std::string_view::npos) {
            comment = s.substr(h + 1);
            s = s.substr(0, h);
        }
        const auto w = words(s);
        if (w.empty())
            continue;
        if (!numeric(w[0])) { // a section keyword
            if (n_atoms < 0)
                throw fail("no 'N atoms' line before the first section");
            if (w[0] == "Atoms") {
                const auto style = words(comment);
                if (!style.empty() && style[0] != "sphere")
                    throw fail("Atoms section of style '" + std::string(style[0]) +
                               "', need 'sphere'");
                sec = Sec::atoms;
                d.atoms.reserve(static_cast<std::size_t>(n_atoms));
            } else if (w[0] == "Velocities") {
                sec = Sec::velocities;
            } else {
                sec = Sec::other;
            }
            continue;
        }
        switch (sec) {
        case Sec::header: {
            if (w.size() == 2 && w[1] == "atoms") {
                if (!parse(w[0], n_atoms) || n_atoms < 0)
                    throw fail("bad atom count");
            } else if (w.size() == 4 && (w[2] == "xlo" || w[2] == "ylo" || w[2] == "zlo")) {
                const int a = w[2][0] - 'x'; // "lo hi xlo xhi"
                if (!parse(w[0], d.lo[a]) || !parse(w[1], d.hi[a]) || !(d.lo[a] < d.hi[a]))
                    throw fail("bad box bounds");
                have_box[a] = true;
            } else if (w.size() == 6 && w[3] == "xy") {
                throw fail("a triclinic box");
            }
            break;
        }
        case Sec::atoms: {
            LammpsSphere a;
            if (w.size() != 7 && w.size() != 10)
                throw fail("an Atoms line needs 'id type diameter density x y z [ix iy iz]'");
            if (!parse(w[0], a.id) || !parse(w[1], a.type) || !parse(w[2], a.diameter) ||
                !parse(w[3], a.density) || !parse(w[4], a.x[0]) || !parse(w[5], a.x[1]) ||
                !parse(w[6], a.x[2]))
                throw fail("unreadable number in an Atoms line");
            if (!(a.diameter > 0) || !(a.density > 0))
                throw fail("diameter and density must be > 0");
            if (!by_id.emplace(a.id, d.atoms.size()).second)
                throw fail("duplicate atom id " + std::to_string(a.id));
            d.atoms.push_back(a);
            break;
        }
        case Sec::velocities: {
            std::int64_t id = 0;
            std::array<double, 6> u{};
            if (w.size() != 7 || !parse(w[0], id))
                throw fail("a Velocities line needs 'id vx vy vz wx wy wz'");
            for (int k = 0; k < 6; ++k)
                if (!parse(w[1 + k], u[k]))
                    throw fail("unreadable number in a Velocities line");
            const auto it = by_id.find(id);
            if (it == by_id.end())
                throw fail("velocity of unknown atom id " + std::to_string(id) +
                           " (Velocities must follow Atoms)");
            auto& a = d.atoms[it->second];
            a.v = {u[0], u[1], u[2]};
            a.omega = {u[3], u[4], u[5]};
            ++n_vel;
            break;
        }
        case Sec::other:
            break;
        }
    }
    if (!have_box[0] || !have_box[1] || !have_box[2])
        throw fail("box bounds xlo xhi, ylo yhi and zlo zhi are all required");
    if (n_atoms <= 0 || static_cast<std::size_t>(n_atoms) != d.atoms.size())
        throw fail("the header says " + std::to_string(n_atoms) + " atoms, the Atoms section has " +
                   std::to_string(d.atoms.size()));
    if (n_vel != 0 && n_vel != d.atoms.size())
        throw fail("Velocities lists " + std::to_string(n_vel) + " of " +
                   std::to_string(d.atoms.size()) + " atoms");
    d.has_velocities = n_vel != 0;
    std::sort(d.atoms.begin(), d.atoms.end(),
              [](const LammpsSphere& a, const LammpsSphere& b) { return a.id < b.id; });
    return d;
}

} // namespace fb::dem
