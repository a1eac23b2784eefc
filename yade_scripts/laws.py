"""The contact laws as YADE objects: the material and the engine chain that computes contacts.

Runs inside YADE (bin/yade). Every scene of the project, from two spheres to the full channel, gets its
contacts from `contact_engines`, so the law is configured in one place.
"""

from yade import wrapper

from contact_law import Material


def brake_mat(material: Material, **overrides):
    """A BrakeMat of `material` (contact_law.Material): its six values set from it, not left to the
    plugin's compiled defaults; overrides: attributes of the BrakeMat (label, or a bad value to test)."""
    return wrapper.BrakeMat(**{**material.as_dict(), **overrides})


def brass(**overrides):
    """A BrakeMat of the study's brass 260 (contact_law/materials/brass260.json)."""
    return brake_mat(Material.brass260(), **overrides)


def geometry_functors(hertzian_walls=True, shear=False):
    """The Ig2 functors of sphere-sphere and box-sphere contacts. The Brake law reads only the
    normal and the overlap, so by default these are the plugin's normal-only functors
    (contact_law/NormalScGeom.hpp: YADE's ScGeom numbers to the bit, without the shear increment
    that costs a third of the geometry); shear=True gives YADE's own, for laws that read shear.
    hertzian_walls: the flag that gives box walls a huge reference radius (R* comes from the
    shapes anyway, in the Ip2 functor)."""
    if shear:
        return [wrapper.Ig2_Sphere_Sphere_ScGeom(), wrapper.Ig2_Box_Sphere_ScGeom(hertzian=hertzian_walls)]
    return [wrapper.Ig2_Sphere_Sphere_NormalScGeom(), wrapper.Ig2_Box_Sphere_NormalScGeom(hertzian=hertzian_walls)]


#: interactions ahead of the loop whose memory the prefetch fetches (yade_scripts/InteractionPrefetch.hpp)
PREFETCH_DISTANCE = 16


def contact_engines(elastic=False, hertzian_walls=True):
    """ForceResetter, collider and the interaction loop of frictionless spheres and box walls.

    elastic: start with the Hertz law (the Brake law's elastic switch) instead of Brake's.
    hertzian_walls: see geometry_functors.
    The loop prefetches the memory of the interactions ahead of it (prefetch_interactions).
    """
    loop = wrapper.InteractionLoop(
        geometry_functors(hertzian_walls),
        [wrapper.Ip2_BrakeMat_BrakeMat_BrakePhys()],
        [wrapper.Law2_ScGeom_BrakePhys_Brake(elastic=elastic)],
    )
    loop.callbacks = [wrapper.InteractionPrefetch(distance=PREFETCH_DISTANCE)]
    return [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_Sphere_Aabb(), wrapper.Bo1_Box_Aabb()]),
        loop,
    ]


def prefetch_interactions(omega=None, distance=PREFETCH_DISTANCE):
    """Give the scene's InteractionLoop the callback that fetches the memory of the interactions
    ahead of it (InteractionPrefetch; the same numbers, to the bit), once: a scene saved without
    it (a state jammed before it) gets it here. distance 0 removes it."""
    omega = omega or wrapper.Omega()
    for engine in omega.engines:
        if isinstance(engine, wrapper.InteractionLoop):
            others = [c for c in engine.callbacks if not isinstance(c, wrapper.InteractionPrefetch)]
            engine.callbacks = others + ([wrapper.InteractionPrefetch(distance=distance)] if distance > 0 else [])


def integrator(damping=0.0):
    """The scenes' NewtonIntegrator: SphereNewtonIntegrator (yade_scripts/SphereNewtonIntegrator.hpp),
    NewtonIntegrator's numbers to the bit without the angular work of granules that cannot rotate
    and without Cundall's damping when it is zero."""
    return wrapper.SphereNewtonIntegrator(damping=damping, gravity=(0, 0, 0), label="newton")


#: engines whose work ArrayStep does (and ImpactProbe, whose questions it answers)
_REPLACED_BY_ARRAY_STEP = ("ForceResetter", "InsertionSortCollider", "InteractionLoop", "NewtonIntegrator",
                           "SphereNewtonIntegrator", "ImpactProbe")


def use_array_step(first, stability_period=0, omega=None, damping=0.0):
    """Replace the scene's step by ArrayStep (yade_scripts/ArrayStep.hpp): the same law, walls and
    leapfrog on flat arrays, the scene's contacts and their histories adopted. The law's elastic
    switch and accumulated dissipation carry over. damping: Cundall's, which the integrator must
    have too (a jammed state's relaxation; an impact has none). Refused (ValueError) for what it
    does not do: another damping than the integrator's, gravity, a time stepper, O.energy. Returns
    the ArrayStep, which answers what the recorders ask of the law and of ImpactProbe. first: the
    first granule's id. leave_array_step gives the scene back to YADE's engines."""
    omega = omega or wrapper.Omega()
    law = brake_law(omega)
    for engine in omega.engines:
        if isinstance(engine, wrapper.NewtonIntegrator) and (engine.damping != damping or tuple(engine.gravity) != (0, 0, 0)):
            raise ValueError(f"ArrayStep: the integrator has damping {engine.damping:g} or gravity "
                             f"{tuple(engine.gravity)}; the array step was asked for damping {damping:g} and has no gravity")
        if isinstance(engine, wrapper.GlobalStiffnessTimeStepper):
            raise ValueError("ArrayStep: the scene has a GlobalStiffnessTimeStepper; the array step keeps dt fixed")
    if omega.trackEnergy:
        raise ValueError("ArrayStep: O.trackEnergy is on; the array step keeps its own energies (elasticEnergy, "
                         "totalPlasticDissipation, work), not O.energy")
    step = wrapper.ArrayStep(first=first, elastic=law.elastic, plasticDissipation=law.totalPlasticDissipation(),
                             stabilityPeriod=stability_period, damping=damping, label="arrayStep")
    step.adopt()
    omega.engines = [step] + [e for e in omega.engines if type(e).__name__ not in _REPLACED_BY_ARRAY_STEP]
    return step


def leave_array_step(step, engines, omega=None):
    """Give the scene back to YADE's engines (`engines`, the scene's before use_array_step), as
    they would have left it: the bodies where the array step has them, and every contact an
    interaction with the array step's state and history, so that the scene saves and steps as if
    YADE's engines had stepped it. The collider and the functors make the interactions in one step
    of zero length (nothing moves); ArrayStep.handBack then writes the contacts' state where the
    granules are and their histories into them, and their forces into the force container; the
    law takes the array step's accumulated dissipation."""
    omega = omega or wrapper.Omega()
    step.publish()
    omega.engines = engines
    dt, omega.dt = omega.dt, 0.0
    run_checked(1, omega)
    omega.dt = dt
    step.handBack()
    step.publish()  # the forces of the contacts as handed back, not of the zero step's fresh histories
    brake_law(omega).initPlasticDissipation(step.totalPlasticDissipation())


def _functor(omega, dispatcher, kind):
    """The first functor of class `kind` in the `dispatcher` (geom/phys/lawDispatcher) of an
    InteractionLoop of the scene, or None."""
    for engine in omega.engines:
        if isinstance(engine, wrapper.InteractionLoop):
            for functor in getattr(engine, dispatcher).functors:
                if isinstance(functor, kind):
                    return functor
    return None


def brake_law(omega=None):
    """The Law2_ScGeom_BrakePhys_Brake functor of the current scene."""
    law = _functor(omega or wrapper.Omega(), "lawDispatcher", wrapper.Law2_ScGeom_BrakePhys_Brake)
    if law is None:
        raise LookupError("the scene has no Law2_ScGeom_BrakePhys_Brake in an InteractionLoop")
    return law


def use_yade_hertz_mindlin(omega=None):
    """Replace the plugin by YADE's own Hertz law (Ip2_FrictMat_FrictMat_MindlinPhys with
    Law2_ScGeom_MindlinPhys_Mindlin, zero friction) on the same bodies: the independent reference
    of the elastic switch. Interactions are cleared, so the next step makes them anew."""
    omega = omega or wrapper.Omega()
    mat = omega.materials[0]
    fm = wrapper.FrictMat(young=mat.young, poisson=mat.poisson, density=mat.density, frictionAngle=0.0)
    omega.materials.append(fm)
    for b in omega.bodies:
        b.material = fm
    loop = [e for e in omega.engines if isinstance(e, wrapper.InteractionLoop)][0]
    loop.geomDispatcher.functors = geometry_functors(hertzian_walls=True, shear=True)  # Mindlin reads shear
    loop.physDispatcher.functors = [wrapper.Ip2_FrictMat_FrictMat_MindlinPhys()]
    loop.lawDispatcher.functors = [wrapper.Law2_ScGeom_MindlinPhys_Mindlin()]
    omega.interactions.clear()


def check_materials(omega=None):
    """Raise ValueError naming the attribute if a BrakeMat of the scene was made invalid after its
    construction (young, poisson and density are inherited and checked only here and by the Ip2)."""
    omega = omega or wrapper.Omega()
    for material in omega.materials:
        if isinstance(material, wrapper.BrakeMat):
            material.check()


def run_checked(steps, omega=None):
    """O.run(steps, wait) with the law's errors raised in Python: the materials are checked before
    the run, and an error the Ip2 functor met inside the parallel loop (which stops the run after
    that step) is raised after it."""
    omega = omega or wrapper.Omega()
    check_materials(omega)
    omega.run(int(steps), True)
    ip2 = _functor(omega, "physDispatcher", wrapper.Ip2_BrakeMat_BrakeMat_BrakePhys)
    if ip2 is not None and ip2.error:
        raise ValueError(ip2.error)
