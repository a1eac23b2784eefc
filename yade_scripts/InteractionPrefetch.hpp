// A callback of the InteractionLoop that fetches, ahead of the loop, the memory the loop will read
// next: the step's cost is mostly loads that miss the caches (docs/speed-accuracy.md, "How cost
// grows"), and each is the end of a chain of pointers (interaction -> body -> state) that the
// processor cannot follow ahead by itself. It reads nothing the loop computes and writes nothing,
// so the numbers are the same to the bit (tests/test_step_cost.py).
#pragma once

#include <core/Callbacks.hpp>

namespace yade { // Cannot have #include directive inside.

class InteractionPrefetch : public IntrCallback {
public:
	FuncPtr     stepInit() override;
	static void ahead(IntrCallback* self, Interaction* I);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(InteractionPrefetch,IntrCallback,"An :yref:`IntrCallback` that prefetches what the :yref:`InteractionLoop` reads for the interactions after the current one (in the order of the container): in four stages: the interaction :yref:`distance<InteractionPrefetch.distance>` places ahead, its geometry, physics and the slots of its bodies 3/4 as far ahead, the bodies half as far, their states and shapes a quarter as far. It changes no number; it pays where the scene does not fit in the processor's caches.",
		((int,distance,16,,"How many interactions ahead the first fetch is made (0: none)."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(InteractionPrefetch);

} // namespace yade
