// See ArrayStep.hpp. Every contact's geometry and force is computed with the operations, in the
// order, of the scenes' own step (contact_law/NormalScGeom.cpp, Brake.cpp, SphereNewtonIntegrator):
// only the order in which a granule's contact forces are summed differs, so the two steps agree to
// round-off (tests/test_array_step.py).

#include "ArrayStep.hpp"
#include "PairKey.hpp"
#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Box.hpp>
#include <pkg/common/ElastMat.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/dem/ScGeom.hpp>

#include <algorithm>
#include <numeric>
#include <unordered_map>

namespace yade { // Cannot have #include directive inside.

YADE_PLUGIN((ArrayStep));
CREATE_LOGGER(ArrayStep);

namespace {
	[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("ArrayStep.adopt: " + what); }
	// an attribute of a plugin's class (BrakeMat, BrakePhys), read by name: this library does not
	// link the plugin's
	template <typename T = double> T attr(const boost::python::dict& attributes, const Serializable& owner, const char* name)
	{
		if (!attributes.has_key(name)) refuse(owner.getClassName() + " has no attribute " + name);
		return boost::python::extract<T>(attributes[name]);
	}
}

/******************** taking the scene and giving it back *******/

brake_law::Pair ArrayStep::pairFor(double R1, double R2) const
{
	const double R_star = brake_law::effective_radius(R1, R2);
	return brake_law::pair_of(scales, R_star, brake_law::plastic_coeff(scales, brake_law::plastic_radius(scales, R_star)));
}

void ArrayStep::adopt()
{
	scene = Omega::instance().getScene().get();
	auto& bodies = *scene->bodies;
	if (Body::id_t(bodies.size()) <= first) refuse("the scene has no granule (no body with id >= first = " + std::to_string(first) + ")");
	const shared_ptr<Material> material = bodies[first] ? bodies[first]->material : nullptr;
	if (!material || material->getClassName() != "BrakeMat") refuse("granule " + std::to_string(first) + " has no BrakeMat");
	adoptMaterial(*material);
	for (const auto& b : bodies)
		if (b && b->material != material) refuse("body " + std::to_string(b->id) + " has another material than the granules");
	adoptGranules();
	adoptWalls();
	std::unordered_map<uint64_t, Contact> known = adoptContacts();
	scene->interactions->clear(); // the contacts are the array step's from now on
	makeVerletList(known);
	adopted = true;
}

void ArrayStep::adoptMaterial(const Material& material)
{
	const boost::python::dict attributes = material.pyDict();
	young                                = static_cast<const ElastMat&>(material).young;
	poisson                              = static_cast<const ElastMat&>(material).poisson;
	sigma_y                              = attr(attributes, material, "sigma_y");
	n                                    = attr(attributes, material, "n");
	p0                                   = attr(attributes, material, "p0");
	scales = brake_law::scales_of(brake_law::effective_modulus(young, poisson, young, poisson), sigma_y, n, p0);
}

void ArrayStep::adoptGranules()
{
	auto&                   bodies = *scene->bodies;
	std::vector<Body::id_t> granules;
	double                  r_max = 0;
	for (Body::id_t g = first; g < Body::id_t(bodies.size()); ++g) {
		const auto sphere = bodies[g] ? dynamic_cast<const Sphere*>(bodies[g]->shape.get()) : nullptr;
		if (!sphere) refuse("body " + std::to_string(g) + " (>= first) is not a sphere: the granules' ids must run from first to the last body");
		granules.push_back(g);
		r_max = std::max(r_max, double(sphere->radius));
	}
	// in the order of a grid of cells two largest radii wide, along x then y: neighbours near in memory
	const auto cellOf = [&](Body::id_t g) {
		const Vector3r& p = bodies[g]->state->pos;
		return std::make_pair(long(std::floor(p[0] / (2 * r_max))), long(std::floor(p[1] / (2 * r_max))));
	};
	std::stable_sort(granules.begin(), granules.end(), [&](Body::id_t a, Body::id_t b) { return cellOf(a) < cellOf(b); });
	id = granules;
	for (auto* v : { &x, &y, &vx, &vy, &fx, &fy, &mass, &radius, &x0, &y0 })
		v->assign(id.size(), 0);
	for (size_t i = 0; i < id.size(); ++i) {
		const State& s = *bodies[id[i]]->state;
		x[i] = s.pos[0], y[i] = s.pos[1], vx[i] = s.vel[0], vy[i] = s.vel[1], mass[i] = s.mass;
		radius[i] = static_cast<const Sphere*>(bodies[id[i]]->shape.get())->radius;
	}
}

void ArrayStep::adoptWalls()
{
	auto&        bodies = *scene->bodies;
	const double cx     = std::accumulate(x.begin(), x.end(), 0.0) / x.size(); // which side of each wall the granules are on
	const double cy     = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
	walls.clear();
	for (Body::id_t w = 0; w < first; ++w) {
		const auto box = bodies[w] ? dynamic_cast<const Box*>(bodies[w]->shape.get()) : nullptr;
		if (!box) refuse("body " + std::to_string(w) + " (< first) is not a box wall");
		const State& s    = *bodies[w]->state;
		const int    axis = box->extents[0] <= box->extents[1] ? 0 : 1; // a wall is thin across its face
		if (s.vel[1 - axis] != 0 || s.vel[2] != 0) refuse("wall " + std::to_string(w) + " moves along its face");
		Wall wall;
		wall.id     = w;
		wall.axis   = axis;
		wall.side   = (axis == 0 ? cx : cy) > s.pos[axis] ? 1 : -1;
		wall.centre = s.pos[axis];
		wall.half   = box->extents[axis];
		wall.vel    = s.vel[axis];
		walls.push_back(wall);
	}
}

std::unordered_map<uint64_t, ArrayStep::Contact> ArrayStep::adoptContacts() const
{
	std::unordered_map<uint64_t, Contact> known; // the real contacts with their histories
	for (const auto& I : *scene->interactions) {
		if (!I->isReal() || !I->phys) continue;
		const Serializable& phys = *I->phys;
		if (phys.getClassName() != "BrakePhys") refuse("contact " + std::to_string(I->getId1()) + "-" + std::to_string(I->getId2()) + " is not a BrakePhys");
		const boost::python::dict a = phys.pyDict();
		Contact                   c;
		c.history  = { attr(a, phys, "d_max"), attr(a, phys, "F_max"), attr(a, phys, "d_R"),
                       attr(a, phys, "Rbar"),  attr(a, phys, "W_L"),   attr(a, phys, "E_p") };
		c.yielded  = attr<bool>(a, phys, "yielded");
		c.d = attr(a, phys, "d"), c.F = attr(a, phys, "F"), c.kn = attr(a, phys, "kn");
		if (const auto geom = dynamic_cast<const ScGeom*>(I->geom.get())) c.nx = geom->normal[0], c.ny = geom->normal[1];
		c.touching = true;
		known.emplace(pairKey(I->getId1(), I->getId2()), c);
	}
	return known;
}

void ArrayStep::publish(bool bodies)
{
	if (!adopted) throw std::logic_error("ArrayStep.publish: adopt() the scene first");
	scene->forces.reset(scene->iter, /*resetAll*/ false);
	for (const Wall& w : walls) {
		Vector3r f = Vector3r::Zero();
		f[w.axis]  = w.force;
		scene->forces.addForce(w.id, f);
	}
	if (bodies) {
		auto& all = *scene->bodies;
		for (size_t i = 0; i < id.size(); ++i) {
			State& s = *all[id[i]]->state;
			s.pos[0] = x[i], s.pos[1] = y[i], s.vel[0] = vx[i], s.vel[1] = vy[i];
			scene->forces.addForce(id[i], Vector3r(fx[i], fy[i], 0));
		}
	}
	scene->forces.sync(); // O.forces.f() reads the summed forces without syncing them
}

boost::python::object ArrayStep::granuleData(Body::id_t from) const
{
	if (!adopted) throw std::logic_error("ArrayStep.granuleData: adopt() the scene first");
	if (from != first) throw std::invalid_argument("ArrayStep.granuleData: the array step holds the granules from id " + std::to_string(first));
	const size_t        n_ = id.size();
	std::vector<double> rows(8 * n_);
	for (size_t i = 0; i < n_; ++i) {
		const size_t   k         = size_t(id[i] - first); // the body-id order of ImpactProbe.granuleData
		const double   values[8] = { x[i], y[i], vx[i], vy[i], fx[i], fy[i], mass[i], radius[i] };
		for (size_t row = 0; row < 8; ++row)
			rows[row * n_ + k] = values[row];
	}
	PyObject* bytes = PyBytes_FromStringAndSize(reinterpret_cast<const char*>(rows.data()), Py_ssize_t(rows.size() * sizeof(double)));
	return boost::python::object(boost::python::handle<>(bytes));
}

/******************** the Verlet list *******/

void ArrayStep::makeVerletList(std::unordered_map<uint64_t, Contact>& known)
{
	const size_t count = id.size();
	const double r_min = *std::min_element(radius.begin(), radius.end());
	const double r_max = *std::max_element(radius.begin(), radius.end());
	const double reach = skin * r_min; // the skin, in metres
	skinLength         = reach;
	const double cell  = 2 * r_max + reach;
	const double xmin = *std::min_element(x.begin(), x.end()), ymin = *std::min_element(y.begin(), y.end());
	const long   nx_c = long((*std::max_element(x.begin(), x.end()) - xmin) / cell) + 1;
	const long   ny_c = long((*std::max_element(y.begin(), y.end()) - ymin) / cell) + 1;
	// a counting sort of the granules by cell
	std::vector<long>   cellOf(count), start(nx_c * ny_c + 1, 0);
	std::vector<size_t> sorted(count);
	for (size_t i = 0; i < count; ++i) {
		cellOf[i] = long((x[i] - xmin) / cell) * ny_c + long((y[i] - ymin) / cell);
		++start[cellOf[i] + 1];
	}
	std::partial_sum(start.begin(), start.end(), start.begin());
	std::vector<long> fill(start.begin(), start.end() - 1);
	for (size_t i = 0; i < count; ++i)
		sorted[fill[cellOf[i]]++] = i;

	std::vector<Contact> next;
	next.reserve(contacts.size() + 16);
	const auto keep = [&](Contact c, uint64_t key) {
		c.marked         = !marked.empty() && marked.count(key); // looked up once a list, not at every record
		const auto found = known.find(key);
		if (found != known.end()) {
			c.history = found->second.history, c.yielded = found->second.yielded, c.touching = found->second.touching;
			c.d = found->second.d, c.F = found->second.F, c.kn = found->second.kn, c.nx = found->second.nx, c.ny = found->second.ny;
		}
		next.push_back(c);
	};
	for (size_t i = 0; i < count; ++i) {
		const long cx = cellOf[i] / ny_c, cy = cellOf[i] % ny_c;
		for (long ax = std::max(0L, cx - 1); ax <= std::min(nx_c - 1, cx + 1); ++ax)
			for (long ay = std::max(0L, cy - 1); ay <= std::min(ny_c - 1, cy + 1); ++ay)
				for (long k = start[ax * ny_c + ay]; k < start[ax * ny_c + ay + 1]; ++k) {
					size_t j = sorted[k];
					if (j <= i) continue;
					const double dx = x[j] - x[i], dy = y[j] - y[i], within = radius[i] + radius[j] + reach;
					if (dx * dx + dy * dy > within * within) continue;
					Contact c;
					c.i = int(id[i] < id[j] ? i : j), c.j = int(id[i] < id[j] ? j : i); // normal from id1 to id2
					c.pair           = pairFor(radius[i], radius[j]);
					c.history.R_bar  = c.pair.R_star;
					keep(c, pairKey(id[i], id[j]));
				}
		for (size_t w = 0; w < walls.size(); ++w) {
			const Wall&  wall = walls[w];
			const double gap  = wall.side * ((wall.axis == 0 ? x[i] : y[i]) - wall.centre) - wall.half;
			if (gap > radius[i] + reach) continue;
			Contact c;
			c.i = int(i), c.j = -1 - int(w);
			c.pair          = pairFor(std::numeric_limits<double>::infinity(), radius[i]);
			c.history.R_bar = c.pair.R_star;
			keep(c, pairKey(wall.id, id[i]));
		}
	}
	contacts.swap(next);
	x0 = x, y0 = y;
	for (auto& w : walls)
		w.centre0 = w.centre;
	candidates = long(contacts.size());
	++rebuilds;
}

bool ArrayStep::verletListStale() const
{
	const double half = 0.5 * skinLength;
	for (const auto& w : walls)
		if (std::abs(w.centre - w.centre0) > half) return true;
	double moved = 0; // squared
	for (size_t i = 0; i < x.size(); ++i)
		moved = std::max(moved, (x[i] - x0[i]) * (x[i] - x0[i]) + (y[i] - y0[i]) * (y[i] - y0[i]));
	return moved > half * half;
}

/******************** the step *******/

void ArrayStep::touch(Contact& c, double d, double nx_, double ny_)
{
	const brake_law::ContactStep step = brake_law::contact_step(c.pair, d, c.history, elastic, c.yielded);
	if (step.dE_p > 0) plasticDissipation += step.dE_p;
	c.kn = step.kn, c.yielded = step.yielded;
	c.touching = true, c.d = d, c.F = step.F, c.nx = nx_, c.ny = ny_;
}

// separation ends the contact and its history, as the law's interaction is removed
void ArrayStep::separate(Contact& c)
{
		if (!c.touching) return;
		const double R_star = c.pair.R_star;
		c.history = {}, c.history.R_bar = R_star;
		c.touching = c.yielded = false, c.d = c.F = c.kn = 0;
}

void ArrayStep::computeForces()
{
	std::fill(fx.begin(), fx.end(), 0.0);
	std::fill(fy.begin(), fy.end(), 0.0);
	for (auto& w : walls)
		w.force = 0;
	for (auto& c : contacts) {
		const size_t i = size_t(c.i);
		if (c.j >= 0) { // Ig2_Sphere_Sphere_NormalScGeom's operations
			const size_t j = size_t(c.j);
			const double r = radius[i] + radius[j], dx = x[j] - x[i], dy = y[j] - y[i];
			const double squared = dx * dx + dy * dy;
			if (!c.touching && squared > r * r) continue;
			const double distance = std::sqrt(squared), d = r - distance;
			if (d <= 0) {
				separate(c);
				continue;
			}
			touch(c, d, dx / distance, dy / distance);
			const double Fx = c.F * c.nx, Fy = c.F * c.ny;
			fx[i] -= Fx, fy[i] -= Fy, fx[j] += Fx, fy[j] += Fy;
		} else { // Ig2_Box_Sphere_NormalScGeom's, for a sphere off the face of an axis-aligned box
			Wall&        w   = walls[size_t(-1 - c.j)];
			const double gap = w.side * ((w.axis == 0 ? x[i] : y[i]) - w.centre) - w.half;
			const double d   = radius[i] - gap;
			if (d <= 0) {
				separate(c);
				continue;
			}
			touch(c, d, w.axis == 0 ? w.side : 0.0, w.axis == 1 ? w.side : 0.0);
			(w.axis == 0 ? fx[i] : fy[i]) += c.F * w.side;
			w.force -= c.F * w.side;
		}
	}
}

void ArrayStep::move(double dt)
{
	// SphereNewtonIntegrator without gravity: Cundall's damping of each acceleration component
	// when damping is set (skipped at zero, as there, so an impact's numbers stay to the bit)
	const auto accel = [&](double force, double m, double vel) {
		const double a = force / m;
		return damping != 0 ? a * (1 - damping * math::sign(a * (vel + 0.5 * dt * a))) : a;
	};
	for (size_t i = 0; i < x.size(); ++i) {
		vx[i] += dt * accel(fx[i], mass[i], vx[i]);
		vy[i] += dt * accel(fy[i], mass[i], vy[i]);
		x[i] += vx[i] * dt;
		y[i] += vy[i] * dt;
	}
	for (auto& w : walls) {
		w.centre += w.vel * dt;
		State& s    = *(*scene->bodies)[w.id]->state; // the walls' bodies move with the step
		s.pos[w.axis] = w.centre;
	}
}

void ArrayStep::action()
{
	if (!adopted) throw std::logic_error("ArrayStep: adopt() the scene before the first step");
	if (verletListStale()) {
		std::unordered_map<uint64_t, Contact> known;
		known.reserve(contacts.size());
		for (const auto& c : contacts)
			if (c.touching || c.history.d_max > 0) known.emplace(pairKey(id1(c), id2(c)), c);
		makeVerletList(known);
	}
	computeForces();
	for (auto& w : walls) { // ImpactProbe's trapezoidal work, with the force by the wall on the granules
		const double onGranules = -w.force;
		if (w.prevDt > 0) work += 0.5 * (w.prevForce + onGranules) * w.prevVel * w.prevDt;
		w.prevForce = onGranules, w.prevVel = w.vel, w.prevDt = scene->dt;
	}
	if (stabilityPeriod > 0 && scene->iter % stabilityPeriod == 0) checkStability();
	move(scene->dt);
}

/******************** what the recorders ask *******/

Real ArrayStep::elasticEnergy() const
{
	Real U = 0;
	for (const auto& c : contacts)
		if (c.touching) U += brake_law::elastic_energy(c.F, c.d, c.history.d_R);
	return U;
}

Real ArrayStep::plasticEnergy() const
{
	Real E = 0;
	for (const auto& c : contacts)
		if (c.touching) E += c.history.E_p;
	return E;
}

namespace {
	// a numpy array of `values` (one copy from a bytes object): 13 lists of Python numbers cost
	// 2.6 ms on the study's channel, a tenth of a record's time
	template <typename T> boost::python::object numpyArray(const std::vector<T>& values, const char* dtype)
	{
		namespace py = boost::python;
		const py::object bytes(py::handle<>(PyBytes_FromStringAndSize(reinterpret_cast<const char*>(values.data()), Py_ssize_t(values.size() * sizeof(T)))));
		return py::import("numpy").attr("frombuffer")(bytes, dtype).attr("copy")();
	}
}

boost::python::dict ArrayStep::contactArrays() const
{
	std::vector<const Contact*> touching; // in the order of (id1, id2), whatever the list's
	for (const auto& c : contacts)
		if (c.touching) touching.push_back(&c);
	std::sort(touching.begin(), touching.end(), [this](const Contact* a, const Contact* b) {
		return std::make_pair(id1(*a), id2(*a)) < std::make_pair(id1(*b), id2(*b));
	});
	const size_t         n_ = touching.size();
	std::vector<int64_t> ids1(n_), ids2(n_);
	std::vector<uint8_t> yielded(n_);
	const char*          names[] = { "d", "F", "d_max", "F_max", "E_p", "F_y", "kn", "nx", "ny", "nz" };
	std::vector<std::vector<double>> columns(10, std::vector<double>(n_));
	for (size_t k = 0; k < n_; ++k) {
		const Contact& c = *touching[k];
		ids1[k] = id1(c), ids2[k] = id2(c), yielded[k] = c.yielded;
		const double values[] = { c.d, c.F, c.history.d_max, c.history.F_max, c.history.E_p, c.pair.F_y, c.kn, c.nx, c.ny, 0.0 };
		for (size_t column = 0; column < 10; ++column)
			columns[column][k] = values[column];
	}
	boost::python::dict out;
	out["id1"]     = numpyArray(ids1, "int64");
	out["id2"]     = numpyArray(ids2, "int64");
	out["yielded"] = numpyArray(yielded, "bool");
	for (size_t column = 0; column < 10; ++column)
		out[names[column]] = numpyArray(columns[column], "float64");
	return out;
}

void ArrayStep::markContacts()
{
	marked.clear();
	for (auto& c : contacts) {
		c.marked = c.touching;
		if (c.touching) marked.insert(pairKey(id1(c), id2(c)));
	}
}

boost::python::dict ArrayStep::contactCounts(Real overlapFraction) const
{
	long n_ = 0, fresh = 0;
	Real ratio = 0;
	for (const auto& c : contacts) {
		if (!c.touching) continue;
		++n_;
		if (!c.marked) ++fresh;
		const double diameter = c.j >= 0 ? radius[size_t(c.i)] + radius[size_t(c.j)] : 2 * radius[size_t(c.i)];
		ratio                 = std::max(ratio, c.d / (overlapFraction * diameter));
	}
	boost::python::dict out;
	out["n_contacts"]        = n_;
	out["n_new"]             = fresh;
	out["max_overlap_ratio"] = ratio;
	return out;
}

void ArrayStep::checkStability()
{
	std::vector<double> kx(id.size(), 0), ky(id.size(), 0);
	for (const auto& c : contacts) {
		if (!c.touching || c.kn <= 0) continue;
		const double sx = c.kn * (c.nx * c.nx), sy = c.kn * (c.ny * c.ny);
		kx[size_t(c.i)] += sx, ky[size_t(c.i)] += sy;
		if (c.j >= 0) kx[size_t(c.j)] += sx, ky[size_t(c.j)] += sy;
		knMax = std::max(knMax, c.kn);
	}
	criticalDt = std::numeric_limits<Real>::infinity();
	for (size_t i = 0; i < id.size(); ++i) {
		const double K = std::max(kx[i], ky[i]);
		if (K > 0) criticalDt = std::min(criticalDt, 2 * std::sqrt(mass[i] / K));
	}
	minCriticalDt = std::min(minCriticalDt, criticalDt);
	maxDtRatio    = std::max(maxDtRatio, scene->dt / criticalDt);
}

long ArrayStep::stopRattlers()
{
	long stopped = 0;
	for (size_t i = 0; i < x.size(); ++i)
		if (fx[i] == 0 && fy[i] == 0 && (vx[i] != 0 || vy[i] != 0)) vx[i] = vy[i] = 0, ++stopped;
	return stopped;
}

void ArrayStep::handBack()
{
	if (!adopted) throw std::logic_error("ArrayStep.handBack: adopt() the scene first");
	// the contacts where the granules are now, as YADE's geometry finds them: the law's evaluation
	// here is what the next step makes first, and it repeats it without effect (the history holds d)
	computeForces();
	namespace py = boost::python;
	const auto pair = [](Body::id_t a, Body::id_t b) { return std::to_string(a) + "-" + std::to_string(b); };
	long       touching = 0;
	for (const auto& c : contacts) {
		if (!c.touching) continue;
		++touching;
		const shared_ptr<Interaction> I = scene->interactions->find(id1(c), id2(c));
		if (!I || !I->isReal() || !I->phys || I->phys->getClassName() != "BrakePhys")
			throw std::runtime_error("ArrayStep.handBack: contact " + pair(id1(c), id2(c)) + " has no real BrakePhys interaction in the scene");
		Serializable& phys = *I->phys;
		const std::pair<const char*, double> values[] = { { "d_max", c.history.d_max }, { "F_max", c.history.F_max }, { "d_R", c.history.d_R },
			                                              { "Rbar", c.history.R_bar },  { "W_L", c.history.W_L },     { "E_p", c.history.E_p },
			                                              { "d", c.d },                 { "F", c.F },                 { "kn", c.kn } };
		for (const auto& [name, value] : values)
			phys.pySetAttr(name, py::object(value));
		phys.pySetAttr("yielded", py::object(c.yielded));
	}
	long real = 0;
	for (const auto& I : *scene->interactions)
		if (I->isReal()) ++real;
	if (real != touching)
		throw std::runtime_error("ArrayStep.handBack: the scene has " + std::to_string(real) + " real interactions, the array step "
		                         + std::to_string(touching) + " contacts");
}

void ArrayStep::resetStability()
{
	criticalDt = minCriticalDt = std::numeric_limits<Real>::infinity();
	knMax = maxDtRatio = 0;
}

} // namespace yade
