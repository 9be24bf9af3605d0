#pragma once
// A system's window on the world: exactly the fields and resources it declared.
//   v.get<particle::Position>()   -> FieldSpan<const double, 3>   (declared in reads)
//   v.get<particle::DragForce>()  -> FieldSpan<double, 3>         (declared in writes/overwrites)
//   v.get<particle::ContactLoad>() -> FieldSpan<double, 6, 8>     (an interleaved field)
//   v.get<NeighborList>()         -> const NeighborList& / NeighborList&
// Asking for anything undeclared is a compile error.
#include "engine/access.hpp"
#include "engine/world.hpp"

namespace fb {

template <class R, class W, class O = Overwrites<>>
class View;

template <class... Rs, class... Ws, class... Os>
class View<Reads<Rs...>, Writes<Ws...>, Overwrites<Os...>> {
    using R = Reads<Rs...>;
    using W = Writes<Ws...>;
    using O = Overwrites<Os...>;

public:
    explicit View(World& w) noexcept : w_(&w) {}

    // Constrained (not static_assert) so that tests can check that undeclared access does not
    // compile: requires { view.template get<T>(); } is false for undeclared T.
    template <Declarable T>
        requires(contains_v<T, R> || contains_v<T, W> || contains_v<T, O>)
    [[nodiscard]] decltype(auto) get() const {
        constexpr bool mutable_ = contains_v<T, W> || contains_v<T, O>;
        if constexpr (FieldTag<T>) {
            if constexpr (mutable_)
                return w_->set(T::entity).template span<T>();
            else
                return w_->set(T::entity).template cspan<T>();
        } else {
            if constexpr (mutable_)
                return static_cast<T&>(w_->get<T>());
            else
                return static_cast<const T&>(w_->get<T>());
        }
    }

    // Entity counts may be read by anyone: they change only at sync points.
    [[nodiscard]] std::size_t size(EntityKind k) const noexcept { return w_->set(k).size(); }

private:
    World* w_;
};

template <class S>
using ViewOf = View<typename S::reads, typename S::writes, overwrites_of_t<S>>;

} // namespace fb
