// See ImpactProbe.hpp.

#include "ImpactProbe.hpp"
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((ImpactProbe));

void ImpactProbe::action()
{
	scene->forces.sync();
	for (const auto id : ids) {
		const auto& body = Body::byId(id, scene);
		work -= scene->forces.getForce(id).dot(body->state->vel) * scene->dt;
	}
}

boost::python::dict ImpactProbe::granuleArrays(Body::id_t first) const
{
	namespace py = boost::python;
	py::list x, y, vx, vy, mass, radius;
	const Scene* sc = Omega::instance().getScene().get();
	for (const auto& b : *sc->bodies) {
		if (!b || b->id < first) continue;
		const auto sphere = dynamic_cast<const Sphere*>(b->shape.get());
		if (!sphere) continue;
		x.append(b->state->pos[0]);
		y.append(b->state->pos[1]);
		vx.append(b->state->vel[0]);
		vy.append(b->state->vel[1]);
		mass.append(b->state->mass);
		radius.append(sphere->radius);
	}
	py::dict out;
	out["x"]      = x;
	out["y"]      = y;
	out["vx"]     = vx;
	out["vy"]     = vy;
	out["mass"]   = mass;
	out["radius"] = radius;
	return out;
}

} // namespace yade
