// A restarted run must continue bit-identically to an uninterrupted one, and a checkpoint that is
// truncated, corrupted, of another format version or of another scenario must be refused.
#include "components/particle_fields.hpp"
#include "engine/checkpoint.hpp"
#include "scene_util.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace fb;
namespace fs = std::filesystem;

namespace {
std::vector<char> slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void dump(const std::string& p, const std::vector<char>& b) {
    std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}
} // namespace

// Scenes to check; each scene issue adds its own here.
static const char* const restart_scenes[] = {"free-fall", "settle-bed", "packed-bed-ergun", "geldart-b-bubble"};

TEST_CASE("restart continues bit-identically") {
    for (const char* scene : restart_scenes) {
        CAPTURE(scene);
        RunOptions opt;
        opt.quiet = true;
        const int n = 50;
        auto ref = test::build(scene, "smoke");
        ref->prepare(opt);
        for (int i = 0; i < 2 * n; ++i)
            ref->step();

        auto first = test::build(scene, "smoke");
        first->prepare(opt);
        for (int i = 0; i < n; ++i)
            first->step();
        const std::string path = std::string("test_restart_") + scene + ".ckpt";
        first->write_checkpoint(path);
        CHECK_FALSE(fs::exists(path + ".tmp"));

        auto second = test::build(scene, "smoke");
        second->load_checkpoint(path);
        second->prepare(opt);
        CHECK(second->step_index() == n);
        for (int i = 0; i < n; ++i)
            second->step();
        CHECK(second->time() == ref->time());
        CHECK(test::first_difference(ref->world(), second->world()) == "");
        fs::remove(path);
    }
}

// A restart may change the time step (the gas-step knob of bench/speed_error.py does). The time
// must go on from the checkpoint's t, not from n x the new dt: before the fix a bed fluidized to
// t = 0.1 s in 10 000 steps of 1e-5 s restarted at "t = 0.2 s" with run.dt = 2e-5. Free fall is
// exact under velocity Verlet (constant acceleration), so at the same simulated time the
// positions agree with the uninterrupted run to round-off whatever the step.
TEST_CASE("a restart with another run.dt goes on from the checkpoint's time") {
    RunOptions opt;
    opt.quiet = true;
    const int n = 40;
    auto first = test::build("free-fall", "smoke");
    first->prepare(opt);
    const double dt = first->time_step();
    for (int i = 0; i < n; ++i)
        first->step();
    const double t1 = first->time();
    const std::string path = "test_restart_new_dt.ckpt";
    first->write_checkpoint(path);

    auto ref = test::build("free-fall", "smoke");
    ref->prepare(opt);
    for (int i = 0; i < 2 * n; ++i)
        ref->step();

    char half[32];
    std::snprintf(half, sizeof half, "run.dt=%.17g", 0.5 * dt);
    auto second = test::build("free-fall", "smoke", {half});
    second->load_checkpoint(path);
    second->prepare(opt);
    CHECK(second->time() == t1);
    second->step();
    CHECK(second->time() == doctest::Approx(t1 + 0.5 * dt).epsilon(1e-12));
    for (int i = 1; i < 2 * n; ++i)
        second->step();
    CHECK(second->time() == doctest::Approx(ref->time()).epsilon(1e-12));
    auto xa = ref->world().particles().cspan<particle::Position>();
    auto xb = second->world().particles().cspan<particle::Position>();
    REQUIRE(xa.size() == xb.size());
    double worst = 0;
    for (std::size_t i = 0; i < xa.size(); ++i)
        for (int k = 0; k < 3; ++k)
            worst = std::max(worst, std::abs(xa(i, k) - xb(i, k)));
    CHECK(worst < 1e-12); // metres; the box is 4 cm: ~1e4 ulp of room for the rounding

    // run() ends at run.end_time: (end - t1) / (dt/2) steps from the checkpoint, not more.
    auto third = test::build("free-fall", "smoke", {half});
    third->load_checkpoint(path);
    third->run(opt);
    CHECK(third->time() == doctest::Approx(third->end_time()).epsilon(1e-12));
    CHECK(third->step_index() - n == std::llround((third->end_time() - t1) / (0.5 * dt)));
    fs::remove(path);
}

TEST_CASE("truncated, corrupted, foreign-version and foreign-scenario checkpoints are refused") {
    auto sim = test::build("free-fall", "smoke");
    const std::string path = "test_ckpt_bad.ckpt";
    sim->write_checkpoint(path);
    const auto good = slurp(path);

    auto expect_refusal = [&](const std::vector<char>& bytes, const std::string& what) {
        dump(path, bytes);
        auto s2 = test::build("free-fall", "smoke");
        try {
            s2->load_checkpoint(path);
            FAIL("accepted a bad checkpoint: " << what);
        } catch (const CheckpointError& e) {
            CHECK(std::string(e.what()).find(what) != std::string::npos);
        }
    };
    expect_refusal(std::vector<char>(good.begin(), good.end() - 100), "truncated");
    auto corrupt = good;
    corrupt[corrupt.size() / 2] ^= 0x5a;
    expect_refusal(corrupt, "corrupted");
    auto version = good;
    version[8] = 99;
    expect_refusal(version, "format version 99");
    expect_refusal(std::vector<char>{'h', 'e', 'l', 'l', 'o'}, "not a fluidbed checkpoint");

    dump(path, good);
    CHECK(read_checkpoint_header(path).scenario == "free-fall");
    fs::remove(path);
}

namespace {
// One resource whose layout is switched at run time: what an older build wrote (16 bytes) and
// what this build reads (8 bytes), or the other way round.
struct LayoutProbe {
    static constexpr std::string_view name = "layout_probe";
    static inline int doubles = 1;
    double v[2] = {1, 2};
    void save(std::ostream& os) const {
        os.write(reinterpret_cast<const char*>(v), static_cast<std::streamsize>(8 * doubles));
    }
    void load(std::istream& is) {
        is.read(reinterpret_cast<char*>(v), static_cast<std::streamsize>(8 * doubles));
    }
};

void expect_layout_refusal(int written, int read) {
    const std::string path = "test_ckpt_layout.ckpt";
    CheckpointHeader h;
    h.version = checkpoint_format_version;
    h.scenario = "layout";
    LayoutProbe::doubles = written;
    World out;
    out.emplace<LayoutProbe>();
    write_checkpoint(path, out, h);
    LayoutProbe::doubles = read;
    World in;
    in.emplace<LayoutProbe>();
    try {
        read_checkpoint(path, in);
        FAIL("a checkpoint of another resource layout was accepted");
    } catch (const CheckpointError& e) {
        CHECK(std::string(e.what()).find("'layout_probe' has another layout") != std::string::npos);
    }
    fs::remove(path);
}
} // namespace

TEST_CASE("a resource written in another layout is refused by name, not misread") {
    expect_layout_refusal(2, 1); // 16 bytes written, 8 read: bytes left over
    expect_layout_refusal(1, 2); // 8 bytes written, 16 read: a short read
    // The same layout loads (the check itself does not refuse good files).
    LayoutProbe::doubles = 2;
    World out;
    out.emplace<LayoutProbe>();
    CheckpointHeader h;
    h.version = checkpoint_format_version;
    h.scenario = "layout";
    write_checkpoint("test_ckpt_layout.ckpt", out, h);
    World in;
    in.emplace<LayoutProbe>().v[1] = 0;
    read_checkpoint("test_ckpt_layout.ckpt", in);
    CHECK(in.get<LayoutProbe>().v[1] == 2.0);
    fs::remove("test_ckpt_layout.ckpt");
}

namespace {
// The contact columns of checkpoint formats 1 and 2 and the wall columns of format 1, which this
// build keeps in particle::ContactLoad or no longer has.
struct V2ContactForce : FieldOf<double, 3, EntityKind::particle> {
    static constexpr std::string_view name = "contact_force";
};

struct V2ContactTorque : FieldOf<double, 3, EntityKind::particle> {
    static constexpr std::string_view name = "contact_torque";
};
struct V1WallForce : FieldOf<double, 3, EntityKind::particle> {
    static constexpr std::string_view name = "wall_force";
};
struct V1WallTorque : FieldOf<double, 3, EntityKind::particle> {
    static constexpr std::string_view name = "wall_torque";
};

// The file at `path` with its version field set to v, and its checksum made again.
void set_version(const std::string& path, std::uint32_t v) {
    auto b = slurp(path);
    std::memcpy(b.data() + 8, &v, 4);
    const std::size_t body = b.size() - 4 - 8;
    std::uint64_t hash = 1469598103934665603ull; // FNV-1a, as checkpoint.cpp
    for (std::size_t i = 0; i < body; ++i) {
        hash ^= static_cast<unsigned char>(b[i]);
        hash *= 1099511628211ull;
    }
    std::memcpy(b.data() + body, &hash, 8);
    dump(path, b);
}

std::uint64_t bits(double q) {
    return std::bit_cast<std::uint64_t>(q);
}
} // namespace

// Why: the contact load is interleaved in memory (8 values per particle) but written as every
// column is, one component after the other; a round trip through a file, after a reorder, must
// give every bit back at the right particle and component.
TEST_CASE("an interleaved column survives a reorder and a checkpoint bit for bit") {
    using namespace fb::particle;
    World out;
    out.add_fields<ContactLoad, Mass>();
    out.particles().resize(5);
    auto l = out.particles().span<ContactLoad>();
    for (std::size_t i = 0; i < 5; ++i)
        for (int k = 0; k < 6; ++k)
            l(i, k) = (k == 1 && i == 2) ? -0.0 : 10.0 * double(i) + double(k) + 0.125;
    const std::vector<std::uint32_t> new_to_old = {4, 2, 0, 1, 3};
    out.particles().permute(new_to_old);
    const std::string path = "test_ckpt_interleaved.ckpt";
    write_checkpoint(path, out, CheckpointHeader{});
    World in;
    in.add_fields<ContactLoad, Mass>();
    read_checkpoint(path, in);
    auto r = in.particles().cspan<ContactLoad>();
    REQUIRE(r.size() == 5);
    for (std::size_t i = 0; i < 5; ++i)
        for (int k = 0; k < 6; ++k) {
            const std::size_t o = new_to_old[i];
            const double want = (k == 1 && o == 2) ? -0.0 : 10.0 * double(o) + double(k) + 0.125;
            CHECK(bits(r(i, k)) == bits(want));
            CHECK(r.comp(k) + 8 * i == &r(i, k)); // 8 values per particle, in one array
        }
    fs::remove(path);
}

// Why: format 3 keeps the contact force and torque in one column, contact_load; a run
// checkpointed by an older build must start from the forces it left: a version-2 file's
// contact_force and contact_torque go into the load's components 0-2 and 3-5, and a version-1
// file's wall columns are added in besides, contact + wall per component (a zero of either sign
// included), the sum the contact pass forms.
TEST_CASE("version-1 and version-2 checkpoints are read into the contact load") {
    using namespace fb::particle;
    const std::vector<double> fc = {1.5, -0.0, 0.0, -2.25, 1e-300, 3.0};
    const std::vector<double> fw = {0.25, -0.0, -0.0, 2.25, 0.0, -1e-17};
    World out; // as a version-1 build had it
    out.add_fields<V2ContactForce, V2ContactTorque, V1WallForce, V1WallTorque, Mass>();
    out.particles().resize(fc.size());
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < fc.size(); ++i) {
            out.particles().column<V2ContactForce>().comp(k)[i] = fc[i] * (k + 1);
            out.particles().column<V1WallForce>().comp(k)[i] = fw[i] * (k + 1);
            out.particles().column<V2ContactTorque>().comp(k)[i] = -fc[i];
            out.particles().column<V1WallTorque>().comp(k)[i] = fw[i];
            out.particles().column<Mass>().comp(0)[i] = 7.0 + double(i);
        }
    const std::string path = "test_ckpt_v1.ckpt";
    CheckpointHeader h;
    h.scenario = "v1";
    write_checkpoint(path, out, h);
    set_version(path, 1);
    auto fresh = [] {
        auto w = std::make_unique<World>();
        w->add_fields<ContactLoad, Mass>();
        return w;
    };
    auto in = fresh();
    CHECK(read_checkpoint(path, *in).version == 1);
    auto load = in->particles().cspan<ContactLoad>();
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < fc.size(); ++i) {
            CAPTURE(k);
            CAPTURE(i);
            const double f = fc[i] * (k + 1), w = fw[i] * (k + 1);
            CHECK(bits(load(i, k)) == bits(f + w));
            CHECK(bits(load(i, 3 + k)) == bits(-fc[i] + fw[i]));
            CHECK(in->particles().column<Mass>().comp(0)[i] == 7.0 + double(i));
        }
    // -0.0 + -0.0 stays -0.0: the plain sum, as the contact pass forms it.
    CHECK(std::signbit(load(1, 0)));
    // In a version-2 file the wall columns are foreign fields: refused by name, not dropped.
    set_version(path, 2);
    auto in2 = fresh();
    try {
        read_checkpoint(path, *in2);
        FAIL("a version-2 file with a field this build lacks was accepted");
    } catch (const CheckpointError& e) {
        CHECK(std::string(e.what()).find("field 'wall_force'") != std::string::npos);
    }
    // A version-1 file that lacks one of this build's fields is refused too.
    set_version(path, 1);
    auto in3 = fresh();
    in3->add_fields<InvMass>();
    try {
        read_checkpoint(path, *in3);
        FAIL("a checkpoint without one of the scenario's fields was accepted");
    } catch (const CheckpointError& e) {
        CHECK(std::string(e.what()).find("has 2 of this scenario's 3 fields") != std::string::npos);
    }
    fs::remove(path);

    // A version-2 file: the two contact columns, as they are.
    World out2;
    out2.add_fields<V2ContactForce, V2ContactTorque, Mass>();
    out2.particles().resize(fc.size());
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < fc.size(); ++i) {
            out2.particles().column<V2ContactForce>().comp(k)[i] = fc[i] * (k + 1);
            out2.particles().column<V2ContactTorque>().comp(k)[i] = fw[i] - double(k);
        }
    write_checkpoint(path, out2, h);
    set_version(path, 2);
    auto in4 = fresh();
    CHECK(read_checkpoint(path, *in4).version == 2);
    auto load4 = in4->particles().cspan<ContactLoad>();
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < fc.size(); ++i) {
            CHECK(bits(load4(i, k)) == bits(fc[i] * (k + 1)));
            CHECK(bits(load4(i, 3 + k)) == bits(fw[i] - double(k)));
        }
    // Written by this build's version, contact_force is a foreign field.
    set_version(path, checkpoint_format_version);
    auto in5 = fresh();
    try {
        read_checkpoint(path, *in5);
        FAIL("a current-version file with the old contact columns was accepted");
    } catch (const CheckpointError& e) {
        CHECK(std::string(e.what()).find("field 'contact_force'") != std::string::npos);
    }
    fs::remove(path);
}
