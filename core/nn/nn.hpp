#pragma once
// The neural-network module (isc3_nn): one include for users.
#include "core/nn/adam.hpp"
#include "core/nn/encoder_decoder.hpp"
#include "core/nn/layers.hpp"
#include "core/nn/loss.hpp"
#include "core/nn/lstm.hpp"
#include "core/nn/mlp.hpp"
#include "core/nn/parameters.hpp"
#include "core/nn/tensor_file.hpp"
