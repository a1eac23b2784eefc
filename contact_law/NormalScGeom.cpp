// Normal-only contact geometry: see NormalScGeom.hpp. Every quantity is computed with the same
// floating-point operations, in the same order, as YADE's Ig2_*_ScGeom functors, so a normal law
// gets the same numbers to the bit (tests/test_lean_step.py).

#include "NormalScGeom.hpp"

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((Ig2_Sphere_Sphere_NormalScGeom)(Ig2_Box_Sphere_NormalScGeom));

namespace {
	// the contact's geometry, made when the contact is new
	ScGeom& scGeomOf(const shared_ptr<Interaction>& contact)
	{
		if (!contact->geom) contact->geom = shared_ptr<ScGeom>(new ScGeom());
		return *static_cast<ScGeom*>(contact->geom.get());
	}
}

/******************** Ig2_Sphere_Sphere_NormalScGeom *******/
bool Ig2_Sphere_Sphere_NormalScGeom::go(
        const shared_ptr<Shape>&       shape1,
        const shared_ptr<Shape>&       shape2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& contact)
{
	const Real r1     = static_cast<const Sphere*>(shape1.get())->radius;
	const Real r2     = static_cast<const Sphere*>(shape2.get())->radius;
	const Real reach  = r1 + r2;
	Vector3r   branch = (state2.pos + shift2) - state1.pos;
	// a pair whose bounds overlap but whose spheres do not touch stays potential (a third of the
	// pairs the loop visits: squares' bounds overlap diagonally); a product, not pow, decides it
	if (!contact->isReal() && !force && branch.squaredNorm() > reach * reach) return false;
	ScGeom&    geom     = scGeomOf(contact);
	const Real distance = branch.norm();
	branch /= distance;
	geom.normal           = branch;
	geom.penetrationDepth = reach - distance;
	geom.contactPoint     = state1.pos + (r1 - 0.5 * geom.penetrationDepth) * branch;
	geom.radius1          = r1;
	geom.radius2          = r2;
	return true;
}

bool Ig2_Sphere_Sphere_NormalScGeom::goReverse(
        const shared_ptr<Shape>&       shape1,
        const shared_ptr<Shape>&       shape2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& contact)
{
	return go(shape1, shape2, state2, state1, -shift2, force, contact);
}

/******************** Ig2_Box_Sphere_NormalScGeom **********/
bool Ig2_Box_Sphere_NormalScGeom::go(
        const shared_ptr<Shape>&       shape1,
        const shared_ptr<Shape>&       shape2,
        const State&                   boxState,
        const State&                   sphereState,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& contact)
{
	const Vector3r& half   = static_cast<const Box*>(shape1.get())->extents;
	const Real      r      = static_cast<const Sphere*>(shape2.get())->radius;
	const Vector3r  centre = sphereState.pos + shift2;
	const Vector3r  rel    = centre - boxState.pos; // box centre to sphere centre, global axes
	const Matrix3r  boxToGlobal = boxState.ori.toRotationMatrix();
	const Matrix3r  globalToBox = boxToGlobal.transpose();
	const Vector3r  local       = globalToBox * rel;
	// the point of the box nearest to the sphere's centre, in the box's axes
	const Vector3r nearest = local.cwiseMax(-half).cwiseMin(half);
	Vector3r       normal, contactPoint;
	Real           depth;
	if (nearest != local) { // the centre is outside the box: the usual contact
		const Vector3r surface  = boxToGlobal * nearest; // from the box centre, global axes
		const Vector3r toNearest = surface - rel;         // from the sphere centre
		depth                    = r - toNearest.norm();
		if (depth < 0 && !contact->isReal() && !force) return false;
		const Vector3r direction = toNearest.normalized();
		contactPoint             = 0.5 * ((surface + boxState.pos) + (centre + direction * r));
		normal                   = -direction;
	} else { // the centre is inside: push it out through the nearest face
		int axis = 0;
		for (int i = 1; i < 3; i++)
			if (half[i] - math::abs(local[i]) < half[axis] - math::abs(local[axis])) axis = i;
		const Real faceDistance = half[axis] - math::abs(local[axis]);
		Vector3r   faceNormal   = Vector3r::Zero();
		faceNormal[axis]        = local[axis] > 0 ? 1.0 : -1.0;
		const Vector3r outward  = (boxToGlobal * faceNormal).normalized();
		const Vector3r onFace   = sphereState.pos + outward * faceDistance;
		const Vector3r deepest  = sphereState.pos - outward * r;
		normal                  = (onFace - deepest).normalized();
		depth                   = (onFace - deepest).norm();
		contactPoint            = 0.5 * (onFace + deepest);
	}
	ScGeom& geom          = scGeomOf(contact);
	geom.normal           = normal;
	geom.penetrationDepth = depth;
	geom.contactPoint     = contactPoint;
	geom.radius1          = hertzian ? 1e8 * r : r; // the factor of Ig2_Box_Sphere_ScGeom
	geom.radius2          = r;
	return true;
}

bool Ig2_Box_Sphere_NormalScGeom::goReverse(
        const shared_ptr<Shape>&       shape1,
        const shared_ptr<Shape>&       shape2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& contact)
{
	contact->swapOrder();
	return go(shape2, shape1, state2, state1, -shift2, force, contact);
}

} // namespace yade
