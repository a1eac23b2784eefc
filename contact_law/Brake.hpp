// Brake's elastoplastic normal contact law for frictionless spheres (and flat walls), with the
// elastic Hertz law as a switch of the same classes: YADE's classes and attributes. The law's
// arithmetic is contact_law/brake_law.hpp, shared with LAMMPS. Equations: docs/model.md section 2; the
// numpy twin in contact_law/brake.py computes the same numbers and is what the tests compare against.
#pragma once

#include <core/Dispatching.hpp>
#include <pkg/common/ElastMat.hpp>
#include <pkg/common/NormShearPhys.hpp>
#include <pkg/dem/ScGeom.hpp>

#include <lib/base/openmp-accu.hpp>

#include "BrakeDefaults.hpp" // generated from contact_law/brass260.json
#include "brake_law.hpp"

#include <type_traits>

namespace yade { // Cannot have #include directive inside.

static_assert(std::is_same<Real, double>::value, "brake_law.hpp computes in double: build YADE with YADE_REAL_BIT=64");

/******************** BrakeMat *********************************/
class BrakeMat : public ElastMat {
public:
	virtual ~BrakeMat() = default;
	//! Throw std::invalid_argument naming the first attribute that makes the law meaningless.
	void check() const;
	void postLoad(BrakeMat&) { check(); }

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(BrakeMat,ElastMat,"Elastoplastic material of Brake's normal contact law (:yref:`Law2_ScGeom_BrakePhys_Brake`). Defaults are brass 260 (young 115 GPa, poisson 0.3, density 8530 kg/m^3). Invalid values are refused with an error naming the attribute.",
		((Real,sigma_y,BRAKE_DEFAULT_SIGMA_Y,Attr::triggerPostLoad,"Yield stress $\\sigma_y$ [Pa]."))
		((Real,n,BRAKE_DEFAULT_N,Attr::triggerPostLoad,"Meyer hardening exponent $n$ of the fully plastic regime, $F \\propto a^n$ [-]; must be >= 2."))
		((Real,p0,BRAKE_DEFAULT_P0,Attr::triggerPostLoad,"Plastic-flow contact pressure $p_0$ [Pa]; must exceed $\\sigma_y/(3\\sqrt{0.3842})$ so that full plastic flow starts after yield ($d_p > d_y$)."))
		,
		/*ctor*/
		createIndex();
		young   = BRAKE_DEFAULT_YOUNG;
		poisson = BRAKE_DEFAULT_POISSON;
		density = BRAKE_DEFAULT_DENSITY;
		,
		.def("check",&BrakeMat::check,"Raise ValueError if an attribute (including the inherited young, poisson, density) is out of range.")
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BrakeMat, ElastMat);
};
REGISTER_SERIALIZABLE(BrakeMat);

/******************** BrakePhys *********************************/
class BrakePhys : public NormShearPhys {
public:
	virtual ~BrakePhys() = default;
	//! The contact's constants and force laws (brake_law.hpp).
	brake_law::Pair pair() const { return { E_star, R_star, n, kno, d_y, F_y, d_p, plasticCoeff }; }
	//! The loading history, as brake_law advances it.
	brake_law::History history() const { return { d_max, F_max, d_R, Rbar, W_L, E_p }; }
	void               setHistory(const brake_law::History& h)
	{
		d_max = h.d_max;
		F_max = h.F_max;
		d_R   = h.d_R;
		Rbar  = h.R_bar;
		W_L   = h.W_L;
		E_p   = h.E_p;
	}
	//! Elastic energy stored at the current overlap, 2/5 F (d - d_R) [J].
	Real elasticEnergy() const { return brake_law::elastic_energy(F, d, d_R); }

	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR(BrakePhys,NormShearPhys,"Physics of a frictionless contact under Brake's elastoplastic law (normal force only): the constants of the pair, set by :yref:`Ip2_BrakeMat_BrakeMat_BrakePhys`, and the per-contact loading history, advanced by :yref:`Law2_ScGeom_BrakePhys_Brake`. :yref:`NormPhys.kn` holds the stiffness that bounds the stable time step: the Hertz stiffness at $\\max(d, d_{max})$, which is the elastic unloading stiffness of a yielded contact.",
		// constants of the pair
		((Real,E_star,0,Attr::readonly,"Effective modulus $E^*$ [Pa]; $E/(2(1-\\nu^2))$ for like materials."))
		((Real,R_star,0,Attr::readonly,"Effective radius $R^*=(1/R_1+1/R_2)^{-1}$ [m]; a flat wall has infinite radius, so $R^*$ is the sphere's radius."))
		((Real,kno,0,Attr::readonly,"Hertz coefficient $\\frac43 E^*\\sqrt{R^*}$ [N/m^1.5]."))
		((Real,d_y,0,Attr::readonly,"Yield overlap $d_y$ [m]."))
		((Real,F_y,0,Attr::readonly,"Yield force $F_y=F_H(d_y)$ [N]."))
		((Real,d_p,0,Attr::readonly,"Overlap of the onset of full plastic flow $d_p$ [m]."))
		((Real,a_p,0,Attr::readonly,"Contact radius at full plastic flow $a_p=\\sqrt{2R^*d_p}$ [m]."))
		((Real,n,0,Attr::readonly,"Meyer exponent of the pair [-]."))
		((Real,p0,0,Attr::readonly,"Plastic-flow contact pressure of the pair [Pa]."))
		((Real,plasticCoeff,0,(Attr::readonly|Attr::hidden),"$\\pi p_0 / a_p^{n-2}$, so that the fully plastic force is plasticCoeff $a^n$."))
		// history
		((Real,d_max,0,Attr::readonly,"Largest overlap reached on the virgin curve [m] (stays 0 while the law runs elastic)."))
		((Real,F_max,0,Attr::readonly,"Force at $d_{max}$, $F_L(d_{max})$ [N]."))
		((Real,d_R,0,Attr::readonly,"Residual plastic overlap $d_R$ below which the unloaded contact carries no force [m]."))
		((Real,Rbar,0,Attr::readonly,"Deformed radius $\\bar R$ of the elastic unloading branch [m]."))
		((Real,W_L,0,Attr::readonly,"Work of the virgin loading force, $\\int_0^{d_{max}} F_L\\,dd$ [J]."))
		((Real,E_p,0,Attr::readonly,"Plastic energy dissipated in this contact, $W_L - \\frac25 F_{max}(d_{max}-d_R)$ [J]."))
		((bool,yielded,false,Attr::readonly,"The contact has been loaded past its yield overlap ($d_{max}>d_y$; elastic law: $d>d_y$ now)."))
		// current state
		((Real,d,0,Attr::readonly,"Overlap at the last step [m]."))
		((Real,F,0,Attr::readonly,"Magnitude of the normal force at the last step [N] (repulsive)."))
		,
		createIndex();
	);
	// clang-format on
	REGISTER_CLASS_INDEX(BrakePhys, NormShearPhys);
};
REGISTER_SERIALIZABLE(BrakePhys);

/******************** Ip2_BrakeMat_BrakeMat_BrakePhys *******/
class Ip2_BrakeMat_BrakeMat_BrakePhys : public IPhysFunctor {
public:
	void go(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction) override;
	void makePhys(const shared_ptr<Material>& b1, const shared_ptr<Material>& b2, const shared_ptr<Interaction>& interaction);
	FUNCTOR2D(BrakeMat, BrakeMat);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ip2_BrakeMat_BrakeMat_BrakePhys,IPhysFunctor,"Create :yref:`BrakePhys` from two :yref:`BrakeMat`. $R^*$ is taken from the bodies' shapes, not from the geometry functor: a :yref:`Sphere` contributes its radius, any other shape (box, wall, facet) counts as flat, so a wall contact has $R^*=R$ whatever the ``hertzian`` flag of the Ig2 functor. For unlike materials $1/E^*=(1-\\nu_1^2)/E_1+(1-\\nu_2^2)/E_2$ and the material with the lower yield stress sets $\\sigma_y$, $n$ and $p_0$. A material made invalid after construction (see :yref:`BrakeMat.check`) or a contact without a sphere does not throw inside the parallel interaction loop: the first such error is kept in :yref:`error<Ip2_BrakeMat_BrakeMat_BrakePhys.error>` and the run stops after the step.",
		((std::string,error,"",(Attr::readonly|Attr::noSave),"The first error met while creating a contact's physics (empty if none); the run was stopped after that step."))
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(Ip2_BrakeMat_BrakeMat_BrakePhys);

/******************** Law2_ScGeom_BrakePhys_Brake *********/
class Law2_ScGeom_BrakePhys_Brake : public LawFunctor {
public:
	bool go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* contact) override;
	Real elasticEnergy() const;
	Real plasticEnergy() const;
	Real getPlasticDissipation() const { return (Real)plasticDissipation; }
	void initPlasticDissipation(Real value) { plasticDissipation.set(value); }
	boost::python::dict contactArrays() const;
	FUNCTOR2D(ScGeom, BrakePhys);
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(Law2_ScGeom_BrakePhys_Brake,LawFunctor,"Brake's elastoplastic normal contact law, frictionless: virgin loading $F_L$ past $d_{max}$, elastic unloading and reloading on $F_U$ below it, no force below $d_R$; the interaction is removed when the bodies separate. With :yref:`elastic<Law2_ScGeom_BrakePhys_Brake.elastic>` the same contacts follow Hertz's law and their history is left untouched, so a packing jammed elastically starts virgin when the switch is turned off. Forces act along the contact normal only, so spheres get no torque.",
		((bool,elastic,false,,"Use the elastic Hertz law $F_H$ instead of Brake's law (the history is neither used nor advanced)."))
		((OpenMPAccumulator<Real>,plasticDissipation,,,"Total plastic energy dissipated by all contacts since the start (or since :yref:`initPlasticDissipation<Law2_ScGeom_BrakePhys_Brake.initPlasticDissipation>`), including contacts since removed [J]. Also added to O.energy['plastDissip'] when O.trackEnergy is on."))
		((int,plastDissipIx,-1,(Attr::hidden|Attr::noSave),"Index of plastic dissipation in O.energy"))
		,
		/*ctor*/,
		.def("elasticEnergy",&Law2_ScGeom_BrakePhys_Brake::elasticEnergy,"Elastic energy stored in all :yref:`BrakePhys` contacts [J].")
		.def("plasticEnergy",&Law2_ScGeom_BrakePhys_Brake::plasticEnergy,"Sum of :yref:`BrakePhys.E_p` over the contacts that exist now [J].")
		.def("totalPlasticDissipation",&Law2_ScGeom_BrakePhys_Brake::getPlasticDissipation,"Value of :yref:`plasticDissipation<Law2_ScGeom_BrakePhys_Brake.plasticDissipation>` [J].")
		.def("initPlasticDissipation",&Law2_ScGeom_BrakePhys_Brake::initPlasticDissipation,(boost::python::arg("value")=0),"Set the accumulated plastic dissipation (0 by default).")
		.def("contactArrays",&Law2_ScGeom_BrakePhys_Brake::contactArrays,"Per-contact state of every real :yref:`BrakePhys` contact as a dict of equal-length lists: id1, id2, d, F, d_max, F_max, E_p, F_y, kn, yielded, nx, ny, nz (contact normal). One pass in C++, for recorders.")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(Law2_ScGeom_BrakePhys_Brake);

} // namespace yade
