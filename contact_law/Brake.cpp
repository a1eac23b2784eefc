// Brake's elastoplastic normal contact law: see Brake.hpp and docs/model.md section 2.

#include "Brake.hpp"
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <functional>
#include <limits>
#include <sstream>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((BrakeMat)(BrakePhys)(Ip2_BrakeMat_BrakeMat_BrakePhys)(Law2_ScGeom_BrakePhys_Brake));

/******************** BrakeMat *********************************/
void BrakeMat::check() const
{
	auto refuse = [](const char* attribute, const std::string& rule, Real value) {
		std::ostringstream msg;
		msg.precision(17);
		msg << "BrakeMat." << attribute << " must " << rule << ", got " << value;
		throw std::invalid_argument(msg.str()); // ValueError in Python
	};
	brake_law::check_elastic(young, poisson, refuse);
	if (!(density > 0)) refuse("density", "be > 0 kg/m^3", density);
	brake_law::check_plastic(sigma_y, n, p0, refuse);
}

/******************** Ip2_BrakeMat_BrakeMat_BrakePhys *******/
CREATE_LOGGER(Ip2_BrakeMat_BrakeMat_BrakePhys);

void Ip2_BrakeMat_BrakeMat_BrakePhys::go(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction)
{
	if (interaction->phys) return; // constants are set once, when the contact is new
	// go() runs inside the InteractionLoop's OpenMP region, where an exception terminates the
	// process: a bad material or shape is kept in `error`, the run stops after this step, and
	// laws.run_checked raises it in Python. The contact gets an inert phys, as the loop needs one.
	try {
		makePhys(b1, b2, interaction);
	} catch (const std::exception& failure) {
#pragma omp critical(Ip2_BrakeMat_BrakeMat_BrakePhys_error)
		{
			if (error.empty()) error = failure.what();
		}
		scene->stopAtIter = scene->iter + 1;
		interaction->phys = shared_ptr<BrakePhys>(new BrakePhys());
	}
}

void Ip2_BrakeMat_BrakeMat_BrakePhys::makePhys(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction)
{
	const auto mat1 = YADE_CAST<BrakeMat*>(b1.get());
	const auto mat2 = YADE_CAST<BrakeMat*>(b2.get());
	mat1->check(); // attributes may have been changed after construction
	mat2->check();

	// radius from the shape: a sphere has its radius, anything else is flat
	auto radiusOf = [this](Body::id_t id) {
		const auto sphere = dynamic_cast<const Sphere*>(Body::byId(id, scene)->shape.get());
		return sphere ? sphere->radius : std::numeric_limits<Real>::infinity();
	};
	const Real R1 = radiusOf(interaction->getId1());
	const Real R2 = radiusOf(interaction->getId2());
	if (math::isinf(R1) && math::isinf(R2))
		throw std::runtime_error("Ip2_BrakeMat_BrakeMat_BrakePhys: neither body of the contact is a Sphere, so R* is undefined.");

	const BrakeMat*         soft   = brake_law::first_is_softer(mat1->sigma_y, mat2->sigma_y) ? mat1 : mat2;
	const Real              E_star = brake_law::effective_modulus(mat1->young, mat1->poisson, mat2->young, mat2->poisson);
	const brake_law::Scales scales = brake_law::scales_of(E_star, soft->sigma_y, soft->n, soft->p0);
	const Real              R_star = brake_law::effective_radius(R1, R2);
	const Real              a_p    = brake_law::plastic_radius(scales, R_star);
	const brake_law::Pair   pair   = brake_law::pair_of(scales, R_star, brake_law::plastic_coeff(scales, a_p));

	shared_ptr<BrakePhys> phys(new BrakePhys());
	phys->R_star       = pair.R_star;
	phys->E_star       = pair.E_star;
	phys->n            = pair.n;
	phys->p0           = scales.p0;
	phys->kno          = pair.kno;
	phys->d_y          = pair.d_y;
	phys->F_y          = pair.F_y;
	phys->d_p          = pair.d_p;
	phys->a_p          = a_p;
	phys->plasticCoeff = pair.plastic_coeff;
	phys->Rbar         = R_star;
	interaction->phys  = phys;
}

/******************** Law2_ScGeom_BrakePhys_Brake *********/
CREATE_LOGGER(Law2_ScGeom_BrakePhys_Brake);

bool Law2_ScGeom_BrakePhys_Brake::go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* contact)
{
	const ScGeom* geom = static_cast<ScGeom*>(ig.get());
	BrakePhys*    phys = static_cast<BrakePhys*>(ip.get());
	const Real    d    = geom->penetrationDepth;
	if (d <= 0) return false; // separation ends the contact and its history

	brake_law::History          history = phys->history();
	const brake_law::ContactStep step    = brake_law::contact_step(phys->pair(), d, history, elastic, phys->yielded);
	if (!elastic) phys->setHistory(history);
	if (step.dE_p > 0) {
		plasticDissipation += step.dE_p;
		if (scene->trackEnergy) scene->energy->add(step.dE_p, "plastDissip", plastDissipIx, /*reset*/ false);
	}
	phys->kn          = step.kn;
	phys->yielded     = step.yielded;
	phys->d           = d;
	phys->F           = step.F;
	phys->normalForce = step.F * geom->normal;
	scene->forces.addForce(contact->getId1(), -phys->normalForce);
	scene->forces.addForce(contact->getId2(), phys->normalForce);
	return true;
}

namespace {
	template <typename Visit> void forEachBrakeContact(Visit visit)
	{
		const Scene* scene = Omega::instance().getScene().get();
		for (const auto& I : *scene->interactions) {
			if (!I->isReal()) continue;
			if (const auto phys = dynamic_cast<const BrakePhys*>(I->phys.get())) visit(*I, *phys);
		}
	}
}

Real Law2_ScGeom_BrakePhys_Brake::elasticEnergy() const
{
	Real U = 0;
	forEachBrakeContact([&U](const Interaction&, const BrakePhys& phys) { U += phys.elasticEnergy(); });
	return U;
}

Real Law2_ScGeom_BrakePhys_Brake::plasticEnergy() const
{
	Real E = 0;
	forEachBrakeContact([&E](const Interaction&, const BrakePhys& phys) { E += phys.E_p; });
	return E;
}

boost::python::dict Law2_ScGeom_BrakePhys_Brake::contactArrays() const
{
	namespace py = boost::python;
	using Getter = std::function<py::object(const Interaction&, const BrakePhys&)>;
	auto normal  = [](const Interaction& I, int axis) { return static_cast<const ScGeom*>(I.geom.get())->normal[axis]; };
	const std::vector<std::pair<const char*, Getter>> fields = {
		{ "id1", [](const Interaction& I, const BrakePhys&) { return py::object(I.getId1()); } },
		{ "id2", [](const Interaction& I, const BrakePhys&) { return py::object(I.getId2()); } },
		{ "d", [](const Interaction&, const BrakePhys& p) { return py::object(p.d); } },
		{ "F", [](const Interaction&, const BrakePhys& p) { return py::object(p.F); } },
		{ "d_max", [](const Interaction&, const BrakePhys& p) { return py::object(p.d_max); } },
		{ "F_max", [](const Interaction&, const BrakePhys& p) { return py::object(p.F_max); } },
		{ "E_p", [](const Interaction&, const BrakePhys& p) { return py::object(p.E_p); } },
		{ "F_y", [](const Interaction&, const BrakePhys& p) { return py::object(p.F_y); } },
		{ "kn", [](const Interaction&, const BrakePhys& p) { return py::object(p.kn); } },
		{ "yielded", [](const Interaction&, const BrakePhys& p) { return py::object(p.yielded); } },
		{ "nx", [normal](const Interaction& I, const BrakePhys&) { return py::object(normal(I, 0)); } },
		{ "ny", [normal](const Interaction& I, const BrakePhys&) { return py::object(normal(I, 1)); } },
		{ "nz", [normal](const Interaction& I, const BrakePhys&) { return py::object(normal(I, 2)); } },
	};
	std::vector<py::list> columns(fields.size());
	forEachBrakeContact([&](const Interaction& I, const BrakePhys& phys) {
		for (size_t k = 0; k < fields.size(); k++)
			columns[k].append(fields[k].second(I, phys));
	});
	py::dict out;
	for (size_t k = 0; k < fields.size(); k++)
		out[fields[k].first] = columns[k];
	return out;
}

} // namespace yade
