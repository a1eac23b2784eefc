// Contact geometry for frictionless normal laws: the parts of ScGeom that such a law reads (normal,
// penetration depth, contact point, radii), without ScGeom::precompute's shear increment and
// rotation axes, which only tangential laws use.
#pragma once

#include <core/Dispatching.hpp>
#include <pkg/common/Box.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/dem/ScGeom.hpp>

namespace yade { // Cannot have #include directive inside.

/******************** Ig2_Sphere_Sphere_NormalScGeom *******/
class Ig2_Sphere_Sphere_NormalScGeom : public IGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& shape1,
	        const shared_ptr<Shape>& shape2,
	        const State&             state1,
	        const State&             state2,
	        const Vector3r&          shift2,
	        const bool&              force,
	        const shared_ptr<Interaction>& contact) override;
	bool goReverse(const shared_ptr<Shape>& shape1,
	               const shared_ptr<Shape>& shape2,
	               const State&             state1,
	               const State&             state2,
	               const Vector3r&          shift2,
	               const bool&              force,
	               const shared_ptr<Interaction>& contact) override;
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Sphere_Sphere_NormalScGeom,IGeomFunctor,"Create/update the :yref:`ScGeom` of two :yref:`Spheres<Sphere>` for a frictionless normal law (such as :yref:`Law2_ScGeom_BrakePhys_Brake`): :yref:`normal<GenericSpheresContact.normal>`, :yref:`penetrationDepth<ScGeom.penetrationDepth>`, :yref:`contactPoint<GenericSpheresContact.contactPoint>` and the radii are those of :yref:`Ig2_Sphere_Sphere_ScGeom` (with interactionDetectionFactor 1), to the bit; the shear increment and the rotation of the tangent plane are not computed (:yref:`ScGeom.shearInc` stays zero), so a law that reads shear must not be used with it.");
	// clang-format on
	FUNCTOR2D(Sphere, Sphere);
	DEFINE_FUNCTOR_ORDER_2D(Sphere, Sphere);
};
REGISTER_SERIALIZABLE(Ig2_Sphere_Sphere_NormalScGeom);

/******************** Ig2_Box_Sphere_NormalScGeom **********/
class Ig2_Box_Sphere_NormalScGeom : public IGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& shape1,
	        const shared_ptr<Shape>& shape2,
	        const State&             state1,
	        const State&             state2,
	        const Vector3r&          shift2,
	        const bool&              force,
	        const shared_ptr<Interaction>& contact) override;
	bool goReverse(const shared_ptr<Shape>& shape1,
	               const shared_ptr<Shape>& shape2,
	               const State&             state1,
	               const State&             state2,
	               const Vector3r&          shift2,
	               const bool&              force,
	               const shared_ptr<Interaction>& contact) override;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Box_Sphere_NormalScGeom,IGeomFunctor,"Create/update the :yref:`ScGeom` of a :yref:`Box` and a :yref:`Sphere` for a frictionless normal law: :yref:`normal<GenericSpheresContact.normal>`, :yref:`penetrationDepth<ScGeom.penetrationDepth>`, :yref:`contactPoint<GenericSpheresContact.contactPoint>` and the radii are those of :yref:`Ig2_Box_Sphere_ScGeom` (with interactionDetectionFactor 1), to the bit; the shear increment and the rotation of the tangent plane are not computed (:yref:`ScGeom.shearInc` stays zero), so a law that reads shear must not be used with it.",
		((bool,hertzian,false,,"If True, the box's reference radius (:yref:`ScGeom.refR1`) is 1e8 times the sphere's, as in :yref:`Ig2_Box_Sphere_ScGeom.hertzian`; otherwise both radii are the sphere's."))
	);
	// clang-format on
	FUNCTOR2D(Box, Sphere);
	DEFINE_FUNCTOR_ORDER_2D(Box, Sphere);
};
REGISTER_SERIALIZABLE(Ig2_Box_Sphere_NormalScGeom);

} // namespace yade
