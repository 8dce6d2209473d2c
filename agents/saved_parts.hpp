#pragma once
// Saving and loading an agent's parts (network parameters, optimiser moments) under a name prefix
// from its one list of parts: the agent defines
//   template <class Self, class Visit> static void visit_parts(Self& self, Visit&& visit);
// calling visit(name, part) for each part, where a part has save_into(out, name) and
// load_from(in, name) (nn::Parameters, nn::Adam). Save and load walk the same list, so they cannot
// drift apart.
#include <string>

#include "core/nn/tensor_file.hpp"

namespace isc3 {

template <class Agent>
void save_parts(const Agent& agent, nn::TensorFileWriter& out, const std::string& prefix) {
  Agent::visit_parts(agent, [&](const char* name, const auto& part) { part.save_into(out, prefix + name); });
}

template <class Agent>
void load_parts(Agent& agent, const nn::TensorFileReader& in, const std::string& prefix) {
  Agent::visit_parts(agent, [&](const char* name, auto& part) { part.load_from(in, prefix + name); });
}

}  // namespace isc3
