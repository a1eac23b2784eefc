// See InteractionPrefetch.hpp.

#include "InteractionPrefetch.hpp"
#include <core/Body.hpp>
#include <core/Interaction.hpp>
#include <core/Scene.hpp>
#include <core/State.hpp>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((InteractionPrefetch));

namespace {
	// every cache line of an object, for reading
	template <typename T> void fetch(const T* object, size_t bytes = sizeof(T))
	{
		const char* p = reinterpret_cast<const char*>(object);
		for (size_t offset = 0; offset < bytes; offset += 64)
			__builtin_prefetch(p + offset, 0, 3);
	}

	const Interaction* at(InteractionContainer& interactions, long k)
	{
		return (k < long(interactions.size())) ? interactions[size_t(k)].get() : nullptr;
	}
}

IntrCallback::FuncPtr InteractionPrefetch::stepInit() { return distance > 0 ? &InteractionPrefetch::ahead : nullptr; }

void InteractionPrefetch::ahead(IntrCallback* self, Interaction* I)
{
	// the loop calls this after each real interaction. Four stages, each d/4 interactions apart:
	// each reads a pointer that the stage before fetched, so it finds it in the cache
	const long                  d            = static_cast<InteractionPrefetch*>(self)->distance;
	InteractionContainer&       interactions = *self->scene->interactions;
	const auto&                 body         = self->scene->bodies->body;
	const long                  k            = I->linIx;
	if (const Interaction* J = at(interactions, k + d)) fetch(J);
	if (const Interaction* J = at(interactions, k + 3 * d / 4)) {
		if (J->geom) fetch(J->geom.get(), 192);
		if (J->phys) fetch(J->phys.get(), 192);
		__builtin_prefetch(&body[J->getId1()]);
		__builtin_prefetch(&body[J->getId2()]);
	}
	if (const Interaction* J = at(interactions, k + d / 2)) {
		fetch(body[J->getId1()].get());
		fetch(body[J->getId2()].get());
	}
	if (const Interaction* J = at(interactions, k + d / 4)) {
		for (const Body::id_t id : { J->getId1(), J->getId2() }) {
			const Body* b = body[id].get();
			if (!b) continue;
			if (b->state) fetch(b->state.get());
			if (b->shape) fetch(b->shape.get(), 64);
		}
	}
}

} // namespace yade
