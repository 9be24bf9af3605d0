#pragma once
// One column: `rank` components of `size` values each, in one of two layouts:
//   stride 1 (structure of arrays, the default): each component a contiguous, cache-aligned array;
//   stride S >= rank (interleaved): one cache-aligned array of S values per entity, component k
//     of entity i at [S i + k] (S - rank padding values). Why: a producer whose values are summed
//     by vector, one 64-byte line per entity (the contact load, components/particle_fields.hpp),
//     and read by the integrator as they are, without a pass that copies them into six arrays.
// data(k) points at entity 0's component k, the entities `stride()` values apart; copy_out and
// copy_in move one component as a contiguous array whatever the layout (checkpoints, output).
// Columns are resized, permuted and compacted only at sync points between steps, all columns of a
// set together, so spans taken during a step stay valid for the whole step.
#include "engine/resource_id.hpp"

#include <tbb/cache_aligned_allocator.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <istream>
#include <limits>
#include <memory>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace fb {

class ColumnBase {
public:
    virtual ~ColumnBase() = default;
    [[nodiscard]] virtual std::string_view name() const noexcept = 0;
    [[nodiscard]] virtual int rank() const noexcept = 0;
    // Values between entity i and i + 1 of one component: 1, or the interleaved line's length.
    [[nodiscard]] virtual int stride() const noexcept = 0;
    [[nodiscard]] virtual std::size_t value_bytes() const noexcept = 0;
    [[nodiscard]] virtual bool is_floating() const noexcept = 0;
    virtual void resize(std::size_t n) = 0;
    // new_to_old[i] is the old index of the entity that ends up at i.
    virtual void gather(std::span<const std::uint32_t> new_to_old) = 0;
    // Fill with NaN (floating) or a sentinel, for fields about to be overwritten (debug builds).
    virtual void poison() = 0;
    [[nodiscard]] virtual const void* data(int component) const noexcept = 0;
    [[nodiscard]] virtual void* data(int component) noexcept = 0;
    [[nodiscard]] virtual std::size_t size() const noexcept = 0;
    // Component k of every entity to / from a contiguous array of size() values.
    virtual void copy_out(int k, void* dst) const = 0;
    virtual void copy_in(int k, const void* src) = 0;
};

template <class T>
class Column final : public ColumnBase {
public:
    using Storage = std::vector<T, tbb::cache_aligned_allocator<T>>;

    Column(std::string_view name, int rank, std::size_t n, int stride = 1)
        : name_(name), rank_(rank), stride_(stride), comps_(stride == 1 ? rank : 1) {
        if (stride != 1 && stride < rank)
            throw std::logic_error("column '" + std::string(name) + "': stride "
                                   + std::to_string(stride) + " is below its rank "
                                   + std::to_string(rank));
        resize(n);
    }

    [[nodiscard]] std::string_view name() const noexcept override { return name_; }

    [[nodiscard]] int rank() const noexcept override { return rank_; }

    [[nodiscard]] int stride() const noexcept override { return stride_; }

    [[nodiscard]] std::size_t value_bytes() const noexcept override { return sizeof(T); }

    [[nodiscard]] bool is_floating() const noexcept override {
        return std::is_floating_point_v<T>;
    }

    [[nodiscard]] std::size_t size() const noexcept override { return n_; }

    void resize(std::size_t n) override {
        for (auto& c : comps_)
            c.resize(n * static_cast<std::size_t>(stride_), T{});
        n_ = n;
    }

    void gather(std::span<const std::uint32_t> new_to_old) override {
        const auto s = static_cast<std::size_t>(stride_);
        Storage tmp(new_to_old.size() * s);
        for (auto& c : comps_) {
            for (std::size_t i = 0; i < new_to_old.size(); ++i)
                std::copy_n(c.data() + s * new_to_old[i], s, tmp.data() + s * i);
            c.swap(tmp);
            tmp.resize(new_to_old.size() * s);
        }
        n_ = new_to_old.size();
    }

    void poison() override {
        T bad;
        if constexpr (std::is_floating_point_v<T>)
            bad = std::numeric_limits<T>::quiet_NaN();
        else
            bad = std::numeric_limits<T>::max();
        for (auto& c : comps_)
            std::fill(c.begin(), c.end(), bad);
    }

    [[nodiscard]] const void* data(int k) const noexcept override { return comp(k); }

    [[nodiscard]] void* data(int k) noexcept override { return comp(k); }

    [[nodiscard]] T* comp(int k) noexcept {
        return stride_ == 1 ? comps_[k].data() : comps_[0].data() + k;
    }

    [[nodiscard]] const T* comp(int k) const noexcept {
        return stride_ == 1 ? comps_[k].data() : comps_[0].data() + k;
    }

    void copy_out(int k, void* dst) const override {
        const T* p = comp(k);
        T* out = static_cast<T*>(dst);
        for (std::size_t i = 0; i < n_; ++i)
            out[i] = p[static_cast<std::size_t>(stride_) * i];
    }

    void copy_in(int k, const void* src) override {
        T* p = comp(k);
        const T* in = static_cast<const T*>(src);
        for (std::size_t i = 0; i < n_; ++i)
            p[static_cast<std::size_t>(stride_) * i] = in[i];
    }

private:
    std::string_view name_;
    int rank_;
    int stride_;
    std::size_t n_ = 0;
    std::vector<Storage> comps_; // rank arrays (stride 1), or one interleaved array
};

} // namespace fb
