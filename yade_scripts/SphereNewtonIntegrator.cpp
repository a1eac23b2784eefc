// NewtonIntegrator's step in a leaner loop: see SphereNewtonIntegrator.hpp. Each quantity is the
// expression NewtonIntegrator::action evaluates, in the same order, so the numbers are the same to
// the bit (tests/test_lean_step.py); only work whose result is known (a zero angular acceleration
// of a body that cannot rotate, a damping factor of exactly 1) is skipped.

#include "SphereNewtonIntegrator.hpp"
#include <core/Bound.hpp>
#include <core/Scene.hpp>
#include <core/State.hpp>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((SphereNewtonIntegrator));
CREATE_LOGGER(SphereNewtonIntegrator);

namespace {
	// the state and bound of a body (already in the cache), what moveBody reads
	template <typename T> void prefetchObject(const T* object)
	{
		const char* p = reinterpret_cast<const char*>(object);
		if (p)
			for (size_t offset = 0; offset < sizeof(T); offset += 64)
				__builtin_prefetch(p + offset, 1, 3);
	}

	void prefetchState(const Body* b)
	{
		if (!b) return;
		prefetchObject(b->state.get());
		prefetchObject(b->bound.get());
	}

	// Cundall's non-viscous damping of an acceleration, as NewtonIntegrator::cundallDamp2nd
	void dampAcceleration(Real damping, Real dt, const Vector3r& vel, Vector3r& accel)
	{
		for (int i = 0; i < 3; i++)
			accel[i] *= 1 - damping * math::sign(accel[i] * (vel[i] + 0.5 * dt * accel[i]));
	}
}

bool SphereNewtonIntegrator::leanStepApplies()
{
	if (scene->trackEnergy || scene->isPeriodic || densityScaling) return false;
	// clumps and the aspherical rotation integrator are NewtonIntegrator's (its exactAsphericalRot
	// applies to an aspherical body none of whose rotations is blocked)
	for (const auto& b : *scene->bodies) {
		if (!b) continue;
		if (b->isClump() || b->isClumpMember()) return false;
		if (exactAsphericalRot && b->isAspherical() && (b->state->blockedDOFs & State::DOF_RXRYRZ) == State::DOF_NONE) return false;
	}
	return true;
}

void SphereNewtonIntegrator::moveBody(const shared_ptr<Body>& b, const Real& dt)
{
	State*    state   = b->state.get();
	const int blocked = state->blockedDOFs;
	if (blocked != State::DOF_ALL) {
		const Vector3r& f = scene->forces.getForce(b->getId());
		Vector3r        accel(Vector3r::Zero());
		for (int i = 0; i < 3; i++)
			if (!(blocked & State::axisDOF(i, false))) accel[i] += dampGravity ? f[i] / state->mass + gravity[i] : f[i] / state->mass;
		if (damping != 0 && state->isDamped) dampAcceleration(damping, dt, state->vel, accel);
		if (!dampGravity)
			for (int i = 0; i < 3; i++)
				if (!(blocked & State::axisDOF(i, false))) accel[i] += gravity[i];
		state->vel += dt * accel;
		if ((blocked & State::DOF_RXRYRZ) != State::DOF_RXRYRZ) { // a body that can rotate
			const Vector3r& torque = scene->forces.getTorque(b->getId());
			Vector3r        angAccel(Vector3r::Zero());
			for (int i = 0; i < 3; i++)
				if (!(blocked & State::axisDOF(i, true))) angAccel[i] += torque[i] / state->inertia[i];
			if (damping != 0 && state->isDamped) dampAcceleration(damping, dt, state->angVel, angAccel);
			state->angVel += dt * angAccel;
		}
	}
	state->pos += state->vel * dt;
	// the spherical rotation (an angular velocity may have been set on a body that cannot rotate)
	const Real angle2 = state->angVel.squaredNorm();
	if (angle2 != 0) {
		const Real angle = math::sqrt(angle2);
		state->ori       = Quaternionr(AngleAxisr(angle * dt, state->angVel / angle)) * state->ori;
	}
	state->ori.normalize();
	saveMaximaDisplacement(b);
}

void SphereNewtonIntegrator::action()
{
	if (!leanStepApplies()) {
		NewtonIntegrator::action();
		return;
	}
	scene->forces.sync();
	if (warnNoForceReset && scene->forces.lastReset < scene->iter)
		LOG_WARN("O.forces last reset in step " << scene->forces.lastReset << ", while the current step is " << scene->iter
		                                        << ". Did you forget to include ForceResetter in O.engines?");
	const Real& dt = scene->dt;
	maxVelocitySq  = 0;
#ifdef YADE_OPENMP
	for (Real& threadMax : threadMaxVelocitySq)
		threadMax = 0;
#endif
	// YADE_PARALLEL_FOREACH_BODY's loop, with the bodies ahead fetched into the cache: the loop's
	// cost is the loads of each body's state, which miss once the scene outgrows the caches, and
	// the processor cannot fetch them ahead by itself (a body, then its state: two pointers)
	scene->bodies->updateRealBodies();
	const auto&  body     = scene->bodies->body;
	const auto&  real     = scene->bodies->realBodies;
	const bool   redirect = scene->bodies->useRedirection;
	const long   n        = long(redirect ? real.size() : body.size());
	const auto   bodyAt   = [&](long k) { return body[redirect ? real[k] : k].get(); };
	const long   ahead    = prefetchDistance;
#ifdef YADE_OPENMP
#pragma omp parallel for
#endif
	for (long k = 0; k < n; k++) {
		if (ahead > 0 && k + 2 * ahead < n) __builtin_prefetch(bodyAt(k + 2 * ahead));
		if (ahead > 0 && k + ahead < n) prefetchState(bodyAt(k + ahead));
		const shared_ptr<Body>& b = body[redirect ? real[k] : k];
		if (!b) continue;
		if (mask > 0 && !b->maskCompatible(mask)) continue;
		moveBody(b, dt);
	}
#ifdef YADE_OPENMP
	for (const Real& threadMax : threadMaxVelocitySq)
		maxVelocitySq = math::max(maxVelocitySq, threadMax);
#endif
}

} // namespace yade
