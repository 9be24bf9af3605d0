#include "engine/checkpoint.hpp"

#include "engine/errors.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <vector>

namespace fb {

namespace {
constexpr char magic[8] = {'F', 'L', 'B', 'D', 'C', 'K', 'P', 'T'};
constexpr char trailer[4] = {'E', 'N', 'D', '.'};

std::uint64_t fnv1a(const char* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(p[i]);
        h *= 1099511628211ull;
    }
    return h;
}

class Writer {
public:
    template <class T>
    void pod(const T& v) {
        raw(&v, sizeof v);
    }

    void str(std::string_view s) {
        pod(static_cast<std::uint64_t>(s.size()));
        raw(s.data(), s.size());
    }

    void raw(const void* p, std::size_t n) {
        // resize + memcpy, not insert: g++ 12 -O3 flags insert into an empty vector as a
        // stringop-overflow (a false positive that -Werror turns into a failed build).
        const std::size_t at = buf_.size();
        buf_.resize(at + n);
        if (n)
            std::memcpy(buf_.data() + at, p, n);
    }

    std::vector<char>& buffer() { return buf_; }

private:
    std::vector<char> buf_;
};

class Reader {
public:
    Reader(const std::vector<char>& b, std::string path) : b_(b), path_(std::move(path)) {}

    template <class T>
    T pod() {
        T v;
        raw(&v, sizeof v);
        return v;
    }

    std::string str() {
        const auto n = pod<std::uint64_t>();
        need(n);
        std::string s(b_.data() + pos_, n);
        pos_ += n;
        return s;
    }

    void raw(void* p, std::size_t n) {
        need(n);
        std::memcpy(p, b_.data() + pos_, n);
        pos_ += n;
    }

    [[nodiscard]] std::size_t pos() const { return pos_; }

private:
    void need(std::size_t n) const {
        if (pos_ + n > end_)
            throw CheckpointError("checkpoint '" + path_ + "' is truncated");
    }

public:
    std::size_t end_ = 0;

private:
    const std::vector<char>& b_;
    std::string path_;
    std::size_t pos_ = 0;
};

std::vector<char> read_verified(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw CheckpointError("cannot open checkpoint '" + path + "'");
    std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (b.size() < sizeof magic + 4 || std::memcmp(b.data(), magic, sizeof magic) != 0)
        throw CheckpointError("'" + path + "' is not a fluidbed checkpoint");
    std::uint32_t version = 0;
    std::memcpy(&version, b.data() + sizeof magic, 4);
    if (version < checkpoint_oldest_readable_version || version > checkpoint_format_version)
        throw CheckpointError("checkpoint '" + path + "' has format version " +
                              std::to_string(version) + "; this build reads versions " +
                              std::to_string(checkpoint_oldest_readable_version) + " to " +
                              std::to_string(checkpoint_format_version));
    if (b.size() < sizeof magic + 4 + 8 + sizeof trailer ||
        std::memcmp(b.data() + b.size() - sizeof trailer, trailer, sizeof trailer) != 0)
        throw CheckpointError("checkpoint '" + path + "' is truncated (no end marker)");
    const std::size_t body = b.size() - sizeof trailer - 8;
    std::uint64_t stored = 0;
    std::memcpy(&stored, b.data() + body, 8);
    if (stored != fnv1a(b.data(), body))
        throw CheckpointError("checkpoint '" + path + "' is corrupted (checksum mismatch)");
    b.resize(body);
    return b;
}

ColumnBase* find_column(EntitySet& s, std::string_view name) {
    ColumnBase* a = nullptr;
    s.for_each_column([&](ColumnBase& c) {
        if (c.name() == name)
            a = &c;
    });
    return a;
}

// Columns of older formats that this build keeps inside another column (checkpoint.hpp): the
// file's 3-vector goes into components first..first+2 of `into`; `add` sums it into what is there
// (format 1's wall columns, after the contact columns were read).
struct Legacy {
    std::string_view name, into;
    int first;
    bool add;
    std::uint32_t before; // files of versions below this one have it
};

constexpr Legacy legacy_columns[] = {
    {"contact_force", "contact_load", 0, false, 3},
    {"contact_torque", "contact_load", 3, false, 3},
    {"wall_force", "contact_load", 0, true, 2},
    {"wall_torque", "contact_load", 3, true, 2},
};

const Legacy* legacy_column(std::uint32_t version, std::string_view name) {
    for (const auto& l : legacy_columns)
        if (version < l.before && l.name == name)
            return &l;
    return nullptr;
}

CheckpointHeader parse_header(Reader& r) {
    char m[sizeof magic];
    r.raw(m, sizeof m);
    CheckpointHeader h;
    h.version = r.pod<std::uint32_t>();
    h.scenario = r.str();
    h.params_toml = r.str();
    h.step = r.pod<std::int64_t>();
    h.time = r.pod<double>();
    return h;
}
} // namespace

void write_checkpoint(const std::string& path, World& world, const CheckpointHeader& h) {
    Writer w;
    w.raw(magic, sizeof magic);
    w.pod(checkpoint_format_version);
    w.str(h.scenario);
    w.str(h.params_toml);
    w.pod(h.step);
    w.pod(h.time);
    w.pod(static_cast<std::uint32_t>(entity_kind_count));
    for (int k = 0; k < entity_kind_count; ++k) {
        EntitySet& s = world.set(static_cast<EntityKind>(k));
        w.pod(static_cast<std::uint8_t>(k));
        w.pod(static_cast<std::uint64_t>(s.size()));
        std::uint32_t ncol = 0;
        s.for_each_column([&](ColumnBase&) { ++ncol; });
        w.pod(ncol);
        s.for_each_column([&](ColumnBase& c) {
            w.str(c.name());
            w.pod(static_cast<std::uint32_t>(c.rank()));
            w.pod(static_cast<std::uint32_t>(c.value_bytes()));
            // One component after the other, as contiguous arrays, whatever the layout in memory.
            std::vector<char> comp_buf(c.size() * c.value_bytes());
            for (int comp = 0; comp < c.rank(); ++comp) {
                c.copy_out(comp, comp_buf.data());
                w.raw(comp_buf.data(), comp_buf.size());
            }
        });
    }
    std::uint32_t nres = 0;
    world.for_each_checkpointable([&](World::HolderBase&) { ++nres; });
    w.pod(nres);
    world.for_each_checkpointable([&](World::HolderBase& r) {
        std::ostringstream os(std::ios::binary);
        r.save(os);
        const std::string blob = os.str();
        w.str(r.name());
        w.str(blob);
    });
    auto& buf = w.buffer();
    const std::uint64_t hash = fnv1a(buf.data(), buf.size());
    w.pod(hash);
    w.raw(trailer, sizeof trailer);

    // A name of this process's own: two runs filling the same cache entry at once must not write
    // into one temporary file (the rename is atomic, so either complete file may win).
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
        throw CheckpointError("cannot write checkpoint '" + tmp + "'");
    const bool ok = std::fwrite(buf.data(), 1, buf.size(), f) == buf.size() && std::fflush(f) == 0 &&
                    ::fsync(fileno(f)) == 0;
    std::fclose(f);
    if (!ok) {
        std::filesystem::remove(tmp);
        throw CheckpointError("writing checkpoint '" + tmp + "' failed (disk full?)");
    }
    std::filesystem::rename(tmp, path);
}

CheckpointHeader read_checkpoint_header(const std::string& path) {
    const auto b = read_verified(path);
    Reader r(b, path);
    r.end_ = b.size();
    return parse_header(r);
}

CheckpointHeader read_checkpoint(const std::string& path, World& world) {
    const auto b = read_verified(path);
    Reader r(b, path);
    r.end_ = b.size();
    CheckpointHeader h = parse_header(r);
    const auto nsets = r.pod<std::uint32_t>();
    if (nsets != entity_kind_count)
        throw CheckpointError("checkpoint '" + path + "' has " + std::to_string(nsets) +
                              " entity sets, expected " + std::to_string(entity_kind_count));
    for (std::uint32_t k = 0; k < nsets; ++k) {
        const auto kind = static_cast<EntityKind>(r.pod<std::uint8_t>());
        EntitySet& s = world.set(kind);
        const auto n = r.pod<std::uint64_t>();
        const auto ncol = r.pod<std::uint32_t>();

        // Older formats kept some particle columns apart (checkpoint.hpp): read aside, then
        // placed in the column that holds them now, the format-1 wall columns added last.
        struct Part {
            const Legacy* l;
            std::vector<double> v;
        };

        std::vector<Part> parts;
        std::uint32_t have = 0;
        s.for_each_column([&](ColumnBase&) { ++have; });
        s.resize(n);
        std::uint32_t matched = 0;
        std::vector<std::string_view> matched_into;
        for (std::uint32_t c = 0; c < ncol; ++c) {
            const std::string name = r.str();
            const auto rank = r.pod<std::uint32_t>();
            const auto bytes = r.pod<std::uint32_t>();
            ColumnBase* col = find_column(s, name);
            const Legacy* l =
                kind == EntityKind::particle && !col ? legacy_column(h.version, name) : nullptr;
            if (l && rank == 3 && bytes == sizeof(double)) {
                ColumnBase* into = find_column(s, l->into);
                if (into && into->rank() >= l->first + 3 && into->value_bytes() == sizeof(double)) {
                    Part p{l, std::vector<double>(3 * n)};
                    r.raw(p.v.data(), 3 * n * bytes);
                    parts.push_back(std::move(p));
                    if (!l->add
                        && std::find(matched_into.begin(), matched_into.end(), l->into)
                               == matched_into.end()) {
                        matched_into.push_back(l->into);
                        ++matched;
                    }
                    continue;
                }
            }
            if (!col || col->rank() != static_cast<int>(rank) || col->value_bytes() != bytes)
                throw CheckpointError("checkpoint '" + path + "': field '" + name +
                                      "' does not match this scenario's fields");
            ++matched;
            std::vector<char> comp_buf(n * bytes);
            for (std::uint32_t comp = 0; comp < rank; ++comp) {
                r.raw(comp_buf.data(), comp_buf.size());
                col->copy_in(static_cast<int>(comp), comp_buf.data());
            }
        }
        if (matched != have)
            throw CheckpointError("checkpoint '" + path + "': set '" +
                                  std::string(entity_kind_name(kind)) + "' has " +
                                  std::to_string(matched) + " of this scenario's " +
                                  std::to_string(have) + " fields");
        for (const bool add : {false, true})
            for (const Part& p : parts) {
                if (p.l->add != add)
                    continue;
                ColumnBase* into = find_column(s, p.l->into);
                std::vector<double> comp(n);
                for (int q = 0; q < 3; ++q) {
                    const double* y = p.v.data() + static_cast<std::size_t>(q) * n;
                    if (add) {
                        into->copy_out(p.l->first + q, comp.data());
                        for (std::size_t i = 0; i < n; ++i)
                            comp[i] += y[i];
                        into->copy_in(p.l->first + q, comp.data());
                    } else {
                        into->copy_in(p.l->first + q, y);
                    }
                }
            }
    }
    const auto nres = r.pod<std::uint32_t>();
    for (std::uint32_t i = 0; i < nres; ++i) {
        const std::string name = r.str();
        const std::string blob = r.str();
        World::HolderBase* res = world.resource(name);
        if (!res || !res->checkpointable())
            throw CheckpointError("checkpoint '" + path + "': resource '" + name +
                                  "' is not part of this scenario");
        std::istringstream is(blob, std::ios::binary);
        res->load(is);
        // A blob read short or long means another layout of this resource (another build): refuse
        // it by name instead of running on misread state.
        if (!is || is.peek() != std::char_traits<char>::eof())
            throw CheckpointError("checkpoint '" + path + "': resource '" + name +
                                  "' has another layout than this build's (" +
                                  std::to_string(blob.size()) + " bytes; written by another "
                                  "version of fluidbed?)");
    }
    return h;
}

} // namespace fb
