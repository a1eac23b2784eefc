// One key for an unordered pair of bodies, so a contact is found in a hash set whichever body is first.
#pragma once

#include <core/Body.hpp>

#include <cstdint>
#include <utility>

namespace yade {

inline uint64_t pairKey(Body::id_t a, Body::id_t b)
{
	if (a > b) std::swap(a, b);
	return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

} // namespace yade
