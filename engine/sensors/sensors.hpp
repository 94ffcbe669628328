// The sensor models (encoders, tactile pads, vision) and the object estimator.
#pragma once

#include "engine/sensors/encoders.hpp"
#include "engine/sensors/estimator.hpp"
#include "engine/sensors/pad_contact.hpp"
#include "engine/sensors/tactile.hpp"
#include "engine/sensors/vision.hpp"
