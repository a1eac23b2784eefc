// The impact's whole step on arrays: the channel's granules, its four box walls and Brake's law (or
// its Hertz switch) in flat arrays, as LAMMPS keeps them, instead of YADE's heap objects per body and
// per contact. YADE's own step (ForceResetter, collider, InteractionLoop, integrator) reads some
// 4 KB per granule in ten objects where a step needs about a hundred bytes, so its cost per granule
// grows with the channel once that no longer fits in the caches (docs/speed-accuracy.md). The law's
// arithmetic is contact_law/brake_law.hpp, the one the plugin and LAMMPS use.
#pragma once

#include <core/Body.hpp>
#include <core/GlobalEngine.hpp>

#include "brake_law.hpp"

#include <limits>
#include <unordered_map>
#include <unordered_set>

namespace yade { // Cannot have #include directive inside.

class ArrayStep : public GlobalEngine {
public:
	void                action() override;
	void                adopt();
	void                publish(bool bodies);
	boost::python::object granuleData(Body::id_t first) const;
	Real                elasticEnergy() const;
	boost::python::dict contactArrays() const;
	void                markContacts();
	boost::python::dict contactCounts(Real overlapFraction) const;
	void                checkStability();
	void                resetStability();
	long                stopRattlers();
	void                handBack();

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(ArrayStep,GlobalEngine,"The whole step of a channel of spheres between axis-aligned :yref:`Box` walls under Brake's law or its Hertz switch, on flat arrays: a Verlet list of pairs within a skin (made from a grid of cells), the law of every pair and granule-wall contact with its history, and the leapfrog of :yref:`NewtonIntegrator` (with Cundall's damping when :yref:`damping<ArrayStep.damping>` is set); the walls move at their velocity. It replaces ForceResetter, the collider, the InteractionLoop and the integrator, and answers what the recorders ask of the law and of :yref:`ImpactProbe` (energies, contact arrays and counts, the piston work, the stability watch) with the same names. :yref:`adopt<ArrayStep.adopt>` takes the scene (granules, walls, the contacts' histories of :yref:`BrakePhys`); :yref:`publish<ArrayStep.publish>` writes positions, velocities and forces back to the bodies. Between the two the scene's bodies and interactions are not kept up to date.",
		((Body::id_t,first,4,,"First granule id; the bodies below it are the box walls."))
		((bool,elastic,false,,"Hertz's law instead of Brake's (the history is kept, not advanced)."))
		((Real,young,0,,"Young's modulus of the granules and walls [Pa] (set by adopt from the bodies' material)."))
		((Real,poisson,0,,"Poisson's ratio [-] (set by adopt)."))
		((Real,sigma_y,0,,"Yield stress [Pa] (set by adopt)."))
		((Real,n,0,,"Meyer exponent [-] (set by adopt)."))
		((Real,p0,0,,"Plastic-flow pressure [Pa] (set by adopt)."))
		((Real,damping,0,,"Cundall's non-viscous damping of the granules' accelerations, as :yref:`SphereNewtonIntegrator`'s (a jammed state's relaxation; impacts run without)."))
		((Real,skin,0.5,,"Verlet skin as a fraction of the smallest radius: pairs within their reach plus this are kept, and the list is made anew when a granule (or a wall) has moved half of it."))
		((Real,plasticDissipation,0,,"Plastic energy dissipated since adopt, plus what it started from [J]."))
		((Real,work,0,,"Work done on the granules by the moving walls (ImpactProbe's trapezoidal rule) [J]."))
		((int,stabilityPeriod,10,,"Check the critical step every this many steps (0: never), as ImpactProbe."))
		((Real,criticalDt,std::numeric_limits<Real>::infinity(),Attr::readonly,"As :yref:`ImpactProbe.criticalDt`."))
		((Real,minCriticalDt,std::numeric_limits<Real>::infinity(),Attr::readonly,"As :yref:`ImpactProbe.minCriticalDt`."))
		((Real,knMax,0,Attr::readonly,"As :yref:`ImpactProbe.knMax`."))
		((Real,maxDtRatio,0,Attr::readonly,"As :yref:`ImpactProbe.maxDtRatio`."))
		((long,rebuilds,0,Attr::readonly,"Verlet lists made since adopt."))
		((long,candidates,0,Attr::readonly,"Pairs and granule-wall pairs in the Verlet list now."))
		,
		/*ctor*/,
		.def("adopt",&ArrayStep::adopt,"Take the scene: granules (ids >= first, spheres of one BrakeMat), the walls (boxes below first), the real contacts with their BrakePhys histories; the material's constants. Raises ValueError naming what does not fit.")
		.def("publish",&ArrayStep::publish,(boost::python::arg("bodies")=true),"Write this step's forces on the walls to the force container and, with bodies, the granules' positions, velocities and forces to theirs (for saving, or any reader of the bodies; a record reads granuleData).")
		.def("stopRattlers",&ArrayStep::stopRattlers,"Zero the velocity of every moving granule that no contact touches (its net force exactly zero, as after ForceResetter and the loop); returns how many.")
		.def("handBack",&ArrayStep::handBack,"Evaluate the contacts where the granules are now (the law's evaluation the next step would make first, and repeat without effect), then write every contact's state and history (d, F, kn, yielded and BrakePhys's d_max, F_max, d_R, Rbar, W_L, E_p) into the scene's interaction of the same pair, which YADE's engines have made again (laws.leave_array_step). Raises RuntimeError naming a pair without a real interaction, or an interaction the array step has no contact for.")
		.def("granuleData",&ArrayStep::granuleData,(boost::python::arg("first")=4),"The granules as :yref:`ImpactProbe.granuleData` gives them (8 rows of doubles in the order of body ids: x, y, vx, vy, fx, fy, mass, radius), from the arrays.")
		.def("elasticEnergy",&ArrayStep::elasticEnergy,"Elastic energy of the contacts [J], as the law's.")
		.def("plasticEnergy",&ArrayStep::plasticEnergy,"Sum of E_p over the contacts that exist now [J].")
		.def("totalPlasticDissipation",&ArrayStep::totalPlasticDissipation,"plasticDissipation [J], as the law's.")
		.def("contactArrays",&ArrayStep::contactArrays,"The contacts as the law's contactArrays (id1, id2, d, F, d_max, F_max, E_p, F_y, kn, yielded, nx, ny, nz), in the order of (id1, id2), each a numpy array rather than a list.")
		.def("markContacts",&ArrayStep::markContacts,"As ImpactProbe.markContacts.")
		.def("contactCounts",&ArrayStep::contactCounts,(boost::python::arg("overlapFraction")),"As ImpactProbe.contactCounts.")
		.def("checkStability",&ArrayStep::checkStability,"As ImpactProbe.checkStability.")
		.def("resetStability",&ArrayStep::resetStability,"As ImpactProbe.resetStability.")
	);
	// clang-format on
	Real plasticEnergy() const;
	Real totalPlasticDissipation() const { return plasticDissipation; }

private:
	// granules, in the order of a grid of cells (neighbours near in memory); id[i] is the body id
	std::vector<double>     x, y, vx, vy, fx, fy, mass, radius, x0, y0; // x0, y0: at the last Verlet list
	std::vector<Body::id_t> id;
	struct Wall {
		Body::id_t id;
		int        axis;          // 0: x, 1: y
		double     side;          // +1: granules on the + side of the face
		double     centre, half;  // the box's centre and half thickness along axis (the face: centre + side half)
		double     vel;           // along axis
		double     centre0;       // at the last Verlet list
		double     force = 0;     // this step's force on the wall along axis
		double     prevForce = 0, prevVel = 0, prevDt = 0;
	};
	std::vector<Wall> walls;
	// a pair (j >= 0) or a granule against wall -1 - j; its constants, history and last state
	struct Contact {
		int                i, j;
		brake_law::Pair    pair;
		brake_law::History history;
		double             d = 0, F = 0, kn = 0, nx = 0, ny = 0;
		bool               touching = false, yielded = false;
		bool               marked = false; // its pair in `marked`: touching at the last markContacts
	};
	std::vector<Contact>         contacts;
	std::unordered_set<uint64_t> marked; // the pairs touching at markContacts (contactCounts' new ones are not)
	bool                         adopted    = false;
	double                       skinLength = 0; // the skin of the last Verlet list [m]
	brake_law::Scales            scales;

	void                                  adoptMaterial(const Material& material);
	void                                  adoptGranules();
	void                                  adoptWalls();
	std::unordered_map<uint64_t, Contact> adoptContacts() const;
	brake_law::Pair                       pairFor(double R1, double R2) const;
	void            makeVerletList(std::unordered_map<uint64_t, Contact>& known);
	bool            verletListStale() const;
	void            touch(Contact& c, double d, double nx, double ny);
	static void     separate(Contact& c);
	void            computeForces();
	void            move(double dt);
	Body::id_t      id1(const Contact& c) const { return c.j >= 0 ? std::min(id[c.i], id[c.j]) : walls[-1 - c.j].id; }
	Body::id_t      id2(const Contact& c) const { return c.j >= 0 ? std::max(id[c.i], id[c.j]) : id[c.i]; }
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(ArrayStep);

} // namespace yade
