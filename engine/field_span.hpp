#pragma once
// A lightweight handle on one field's column: `rank` raw pointers plus the entity count.
// Fetched from a View each run and never stored: a resize at a sync point invalidates it.
// Stride is the field's layout (engine/column.hpp): 1 for structure of arrays, S for a field
// interleaved S values per entity; comp(k)[Stride * i] is component k of entity i.
#include <array>
#include <cstddef>
#include <span>

namespace fb {

template <class T, int Rank, int Stride = 1>
class FieldSpan {
public:
    FieldSpan() = default;

    static constexpr int rank = Rank;
    static constexpr int stride = Stride;

    FieldSpan(std::array<T*, Rank> comps, std::size_t n) : c_(comps), n_(n) {}

    [[nodiscard]] std::size_t size() const noexcept { return n_; }

    // Component k of entity i.
    [[nodiscard]] T& operator()(std::size_t i, int k) const noexcept { return c_[k][Stride * i]; }

    // Rank-1 fields read like arrays.
    [[nodiscard]] T& operator[](std::size_t i) const noexcept
        requires(Rank == 1)
    {
        return c_[0][Stride * i];
    }

    [[nodiscard]] T* comp(int k) const noexcept { return c_[k]; }

    [[nodiscard]] std::span<T> span(int k = 0) const noexcept requires(Stride == 1) {
        return {c_[k], n_};
    }

    [[nodiscard]] std::array<T, Rank> get(std::size_t i) const noexcept
        requires(Rank > 1)
    {
        std::array<T, Rank> v;
        for (int k = 0; k < Rank; ++k)
            v[k] = c_[k][Stride * i];
        return v;
    }

    template <class V>
    void set(std::size_t i, const V& v) const noexcept
        requires(Rank > 1)
    {
        for (int k = 0; k < Rank; ++k)
            c_[k][Stride * i] = v[k];
    }

private:
    std::array<T*, Rank> c_{};
    std::size_t n_ = 0;
};

} // namespace fb
