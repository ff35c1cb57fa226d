// The visitor of several lambdas for std::visit: std::visit(Overloaded{[](A&) {}, [](B&) {}}, v).
#pragma once

namespace saccade {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace saccade
