#pragma once
// The three error channels (STYLE.md §10):
//  - debug asserts for invariants (FB_ASSERT, compiled out in Release);
//  - ConfigError / CheckpointError for user mistakes, thrown at setup, caught in main;
//  - PhysicsError for a run that went unstable: names the step, the system and the field.
#include <cassert>
#include <cstdint>
#include <stdexcept>
#include <string>

#define FB_ASSERT(cond) assert(cond)

namespace fb {

// A bad parameter: names the key, the offending value and what is allowed.
class ConfigError : public std::runtime_error {
public:
    ConfigError(std::string key, std::string value, std::string allowed)
        : std::runtime_error("parameter '" + key + "' = '" + value + "' is invalid: allowed " +
                             allowed),
          key_(std::move(key)), value_(std::move(value)), allowed_(std::move(allowed)) {}

    [[nodiscard]] const std::string& key() const noexcept { return key_; }

    [[nodiscard]] const std::string& value() const noexcept { return value_; }

    [[nodiscard]] const std::string& allowed() const noexcept { return allowed_; }

private:
    std::string key_, value_, allowed_;
};

// An unreadable, truncated or foreign checkpoint.
class CheckpointError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Ctrl-C before the run proper began (while a bed was being prepared): nothing half-made is
// kept, cached or checkpointed.
class Interrupted : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The simulation became unphysical (NaN, overlap too large, CFL violated, mass not conserved).
class PhysicsError : public std::runtime_error {
public:
    PhysicsError(std::int64_t step, std::string system, std::string field, const std::string& what)
        : std::runtime_error("step " + std::to_string(step) + ", system '" + system + "', field '" +
                             field + "': " + what),
          step_(step), system_(std::move(system)), field_(std::move(field)) {}

    [[nodiscard]] std::int64_t step() const noexcept { return step_; }

    [[nodiscard]] const std::string& system() const noexcept { return system_; }

    [[nodiscard]] const std::string& field() const noexcept { return field_; }

private:
    std::int64_t step_;
    std::string system_, field_;
};

} // namespace fb
