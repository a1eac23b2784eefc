// See ImpactProbe.hpp.

#include "ImpactProbe.hpp"
#include "PairKey.hpp"
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/NormShearPhys.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/dem/ScGeom.hpp>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((ImpactProbe));

void ImpactProbe::action()
{
	scene->forces.sync();
	if (previous.size() != ids.size()) previous.assign(ids.size(), Previous());
	for (size_t k = 0; k < ids.size(); ++k) {
		// the force of this step acts at the positions the last step moved the body to: the
		// trapezoidal rule over that move, with the last step's velocity and dt
		const Vector3r force = -scene->forces.getForce(ids[k]);
		auto&          p     = previous[k];
		if (p.dt > 0) work += 0.5 * (p.force + force).dot(p.vel) * p.dt;
		p.force = force;
		p.vel   = Body::byId(ids[k], scene)->state->vel;
		p.dt    = scene->dt;
	}
	if (stabilityPeriod > 0 && scene->iter % stabilityPeriod == 0) checkStability();
}

void ImpactProbe::checkStability()
{
	if (!scene) scene = Omega::instance().getScene().get(); // called from Python before any step
	const size_t n = scene->bodies->size();
	stiffness.assign(n, Vector3r::Zero());
	for (const auto& I : *scene->interactions) {
		if (!I->isReal()) continue;
		// every contact law of these scenes has NormShearPhys on ScGeom (checked casts in debug builds)
		const auto phys = YADE_CAST<const NormShearPhys*>(I->phys.get());
		const auto geom = YADE_CAST<const ScGeom*>(I->geom.get());
		if (phys->kn <= 0) continue;
		const Vector3r k = phys->kn * geom->normal.cwiseAbs2();
		stiffness[I->getId1()] += k;
		stiffness[I->getId2()] += k;
		knMax = math::max(knMax, phys->kn);
	}
	criticalDt = std::numeric_limits<Real>::infinity();
	for (const auto& b : *scene->bodies) {
		if (!b || !b->isDynamic()) continue;
		const Real K = stiffness[b->id].maxCoeff();
		if (K > 0) criticalDt = math::min(criticalDt, 2 * math::sqrt(b->state->mass / K));
	}
	minCriticalDt = math::min(minCriticalDt, criticalDt);
	maxDtRatio    = math::max(maxDtRatio, scene->dt / criticalDt);
}

void ImpactProbe::resetStability()
{
	criticalDt = minCriticalDt = std::numeric_limits<Real>::infinity();
	knMax = maxDtRatio = 0;
}

namespace {
	// a sphere's radius, infinite for any other shape (a wall)
	Real radiusOf(const Body* b)
	{
		const auto sphere = dynamic_cast<const Sphere*>(b->shape.get());
		return sphere ? sphere->radius : std::numeric_limits<Real>::infinity();
	}
}

void ImpactProbe::markContacts()
{
	const Scene* sc = Omega::instance().getScene().get();
	marked.clear();
	for (const auto& I : *sc->interactions)
		if (I->isReal()) marked.insert(pairKey(I->getId1(), I->getId2()));
	radii.assign(sc->bodies->size(), 0);
	for (const auto& b : *sc->bodies)
		if (b) radii[b->id] = radiusOf(b.get());
}

boost::python::dict ImpactProbe::contactCounts(Real overlapFraction) const
{
	Scene* sc = Omega::instance().getScene().get();
	long   n = 0, fresh = 0;
	Real   ratio = 0;
	// the radii of markContacts (the bodies of a run do not change), else looked up
	const auto radius = [&](Body::id_t id) { return size_t(id) < radii.size() ? radii[id] : radiusOf(Body::byId(id, sc).get()); };
	for (const auto& I : *sc->interactions) {
		if (!I->isReal()) continue;
		const auto geom = dynamic_cast<const ScGeom*>(I->geom.get());
		if (!geom) continue;
		++n;
		if (!marked.count(pairKey(I->getId1(), I->getId2()))) ++fresh;
		const Real r1 = radius(I->getId1()), r2 = radius(I->getId2());
		const Real diameter = (std::isinf(r1) || std::isinf(r2)) ? 2 * math::min(r1, r2) : r1 + r2;
		ratio = math::max(ratio, geom->penetrationDepth / (overlapFraction * diameter));
	}
	boost::python::dict out;
	out["n_contacts"]        = n;
	out["n_new"]             = fresh;
	out["max_overlap_ratio"] = ratio;
	return out;
}

boost::python::object ImpactProbe::granuleData(Body::id_t first) const
{
	Scene* sc = Omega::instance().getScene().get();
	sc->forces.sync();
	std::vector<std::pair<const Body*, Real>> spheres; // the granule and its radius
	for (const auto& b : *sc->bodies) {
		if (!b || b->id < first) continue;
		if (const auto sphere = dynamic_cast<const Sphere*>(b->shape.get())) spheres.emplace_back(b.get(), sphere->radius);
	}
	// rows of n doubles, written in one pass and handed to Python as one bytes object: a record
	// reads it with numpy.frombuffer, where Python lists of floats cost a millisecond
	const size_t        n = spheres.size();
	std::vector<double> rows(8 * n);
	for (size_t i = 0; i < n; ++i) {
		const Body*     b = spheres[i].first;
		const Vector3r& f = sc->forces.getForce(b->id);
		const double    values[8]
		        = { double(b->state->pos[0]), double(b->state->pos[1]), double(b->state->vel[0]), double(b->state->vel[1]),
		            double(f[0]),             double(f[1]),             double(b->state->mass),   double(spheres[i].second) };
		for (size_t row = 0; row < 8; ++row)
			rows[row * n + i] = values[row];
	}
	PyObject* bytes = PyBytes_FromStringAndSize(reinterpret_cast<const char*>(rows.data()), Py_ssize_t(rows.size() * sizeof(double)));
	return boost::python::object(boost::python::handle<>(bytes));
}

} // namespace yade
