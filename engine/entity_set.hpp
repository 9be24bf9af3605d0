#pragma once
// An entity set (particles, gas cells, faces of one direction): a count and SoA columns keyed by
// field tag. Structural changes (resize, append, reorder by a permutation, removal) apply to every
// column at once and notify listeners (e.g. the contact history, which is indexed by particle),
// so all columns always describe the same entities. They happen only between steps.
//
// Distributed runs later: a set keeps `owned` entities first and may carry `ghost` entities after
// them (halo cell layers, ghost particles); systems loop over owned() and read ghosts.
#include "components/field.hpp"
#include "engine/column.hpp"
#include "engine/field_span.hpp"

#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace fb {

class EntitySet {
public:
    using PermuteListener = std::function<void(std::span<const std::uint32_t> new_to_old)>;

    explicit EntitySet(EntityKind kind) : kind_(kind) {}

    [[nodiscard]] EntityKind kind() const noexcept { return kind_; }

    [[nodiscard]] std::size_t size() const noexcept { return size_; }

    // Entities this process owns (all of them until domain decomposition lands).
    [[nodiscard]] std::size_t owned() const noexcept { return size_ - ghosts_; }

    [[nodiscard]] std::size_t ghosts() const noexcept { return ghosts_; }

    template <FieldTag F>
    void add_field() {
        static_assert(F::rank >= 1);
        if (F::entity != kind_)
            throw std::logic_error("field '" + std::string(F::name) + "' belongs to set '" +
                                   std::string(entity_kind_name(F::entity)) + "', not '" +
                                   std::string(entity_kind_name(kind_)) + "'");
        const ResourceId id = resource_id<F>();
        if (id >= columns_.size())
            columns_.resize(id + 1);
        if (!columns_[id])
            columns_[id] = std::make_unique<Column<typename F::value_type>>(
                F::name, F::rank, size_, field_stride_v<F>);
    }

    template <FieldTag F>
    [[nodiscard]] bool has() const noexcept {
        const ResourceId id = resource_id<F>();
        return id < columns_.size() && columns_[id] != nullptr;
    }

    template <FieldTag F>
    [[nodiscard]] Column<typename F::value_type>& column() {
        const ResourceId id = resource_id<F>();
        if (id >= columns_.size() || !columns_[id])
            throw std::logic_error("field '" + std::string(F::name) + "' is not in set '" +
                                   std::string(entity_kind_name(kind_)) + "'");
        return static_cast<Column<typename F::value_type>&>(*columns_[id]);
    }

    template <FieldTag F>
    [[nodiscard]] FieldSpan<typename F::value_type, F::rank, field_stride_v<F>> span() {
        auto& c = column<F>();
        std::array<typename F::value_type*, F::rank> p;
        for (int k = 0; k < F::rank; ++k)
            p[k] = c.comp(k);
        return {p, size_};
    }

    template <FieldTag F>
    [[nodiscard]] FieldSpan<const typename F::value_type, F::rank, field_stride_v<F>> cspan() {
        auto s = span<F>();
        std::array<const typename F::value_type*, F::rank> p;
        for (int k = 0; k < F::rank; ++k)
            p[k] = s.comp(k);
        return {p, size_};
    }

    [[nodiscard]] ColumnBase* column(ResourceId id) noexcept {
        return id < columns_.size() ? columns_[id].get() : nullptr;
    }

    // Every column, in id order (for checkpoints and VTK).
    template <class Fn>
    void for_each_column(Fn&& fn) {
        for (auto& c : columns_)
            if (c)
                fn(*c);
    }

    void resize(std::size_t n);
    // Appends `count` default-initialised entities and returns the index of the first.
    std::size_t append(std::size_t count);
    void permute(std::span<const std::uint32_t> new_to_old);
    // Keeps the entities whose flag is true, in order.
    void keep_if(std::span<const bool> keep);

    void on_permute(PermuteListener l) { listeners_.push_back(std::move(l)); }

private:
    EntityKind kind_;
    std::size_t size_ = 0;
    std::size_t ghosts_ = 0;
    std::vector<std::unique_ptr<ColumnBase>> columns_;
    std::vector<PermuteListener> listeners_;
};

} // namespace fb
