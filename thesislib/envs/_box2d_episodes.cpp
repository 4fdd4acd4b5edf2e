// The compiled engine's episode loops (thesislib.envs.compiled_box2d): Bipedal-Walker, Bipedal-Kicker
// and 2D-Striker, each in a world this extension builds and owns, on its own copy of Box2D 2.3.8: the
// sdist's 45 sources, the sources the pinned box2d wheel was built from, compiled into this extension by
// thesislib/envs/build_compiled.py (-O3 without -march and with -ffp-contract=off, so the float arithmetic
// is the IEEE operations the source writes, in its order, as in the wheel's build; why: see that
// module's docstring). Every Box2D object an episode touches comes from this copy: the worlds, the bodies,
// the joints, and the shapes (copied field by field from pybox2d's fixture definitions, which share their
// layout, so that their virtual functions are this copy's too). The loop around Box2D is written with the
// double-precision operations, and their order, of the Python loops it replaces
// (thesislib/envs/lean_bipeds.py, thesislib/envs/striker2d.py); the build checks the result against
// the lean engine before it installs the extension, and tests/envs/test_lean_engine.py against the
// gymnasium engine.
//
// The policy MLP (Mlp below) runs the very code numpy runs for `h @ W + b` and `np.tanh(h)`: OpenBLAS's
// cblas_dgemv from numpy's own OpenBLAS, called with the arguments numpy's matmul passes for a vector
// times a C-contiguous matrix (row-major, transposed, lda = columns), the additions in order, and np.tanh
// itself on numpy arrays. So the same kernels run, chosen by the same pins (thesislib.dispatch); layers not
// laid out as numpy's matmul passes them to BLAS are refused (the Python callable then runs instead).

#include <Box2D/Box2D.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <vector>

namespace py = pybind11;

namespace {

// The C++ object behind a pybox2d (SWIG) proxy: int(proxy.this) is its address.
template <class T>
T* ptr(const py::handle& proxy) {
    return reinterpret_cast<T*>(static_cast<std::uintptr_t>(py::int_(proxy.attr("this")).cast<unsigned long long>()));
}

double sign(double a) { return a > 0 ? 1.0 : (a < 0 ? -1.0 : 0.0); }

// Python's math.hypot (CPython's own algorithm, not libm's): called, not re-implemented.
struct Hypot {
    py::object fn = py::module_::import("math").attr("hypot");
    double operator()(double x, double y) const { return fn(x, y).cast<double>(); }
};

// A shape of this Box2D copy holding the fields of a pybox2d shape: the implicit copy assignment copies
// the members (type, radius, vertices, normals, ...) and leaves the virtual table this copy's.
std::unique_ptr<b2Shape> copy_shape(const b2Shape* shape) {
    switch (shape->GetType()) {
        case b2Shape::e_polygon: {
            auto copy = std::make_unique<b2PolygonShape>();
            *copy = *static_cast<const b2PolygonShape*>(shape);
            return copy;
        }
        case b2Shape::e_edge: {
            auto copy = std::make_unique<b2EdgeShape>();
            *copy = *static_cast<const b2EdgeShape*>(shape);
            return copy;
        }
        case b2Shape::e_circle: {
            auto copy = std::make_unique<b2CircleShape>();
            *copy = *static_cast<const b2CircleShape*>(shape);
            return copy;
        }
        default:
            throw std::invalid_argument("a fixture's shape must be a polygon, edge or circle (chains are not copied)");
    }
}

// A pybox2d fixture definition, copied: the same fields, the shape copied into this Box2D copy.
struct FixtureCopy {
    b2FixtureDef def;
    std::unique_ptr<b2Shape> shape;
    explicit FixtureCopy(const py::handle& proxy) {
        const b2FixtureDef* source = ptr<b2FixtureDef>(proxy);
        if (source->shape == nullptr) throw std::invalid_argument("a fixture definition has no shape");
        def = *source;
        def.userData = nullptr;
        shape = copy_shape(source->shape);
        def.shape = shape.get();
    }
};

// gymnasium's lidar callback: the fraction of the last (closest so far) fixture reported.
struct Lidar : b2RayCastCallback {
    float32 fraction = 1.0f;
    float32 ReportFixture(b2Fixture*, const b2Vec2&, const b2Vec2&, float32 f) override {
        fraction = f;
        return f;
    }
};

// gymnasium's contact rules: the hull touching anything ends a Walker episode; a lower leg's ground flag
// follows its last begin / end event (bodies compared by address, as pybox2d's == does).
struct BipedContacts : b2ContactListener {
    b2Body* hull = nullptr;
    b2Body* lower[2] = {nullptr, nullptr};
    bool game_over = false;
    bool ground[2] = {false, false};
    void BeginContact(b2Contact* c) override {
        b2Body* a = c->GetFixtureA()->GetBody();
        b2Body* b = c->GetFixtureB()->GetBody();
        if (hull == a || hull == b) game_over = true;
        for (int i = 0; i < 2; ++i)
            if (lower[i] == a || lower[i] == b) ground[i] = true;
    }
    void EndContact(b2Contact* c) override {
        b2Body* a = c->GetFixtureA()->GetBody();
        b2Body* b = c->GetFixtureB()->GetBody();
        for (int i = 0; i < 2; ++i)
            if (lower[i] == a || lower[i] == b) ground[i] = false;
    }
};

std::vector<double> as_vector(const py::object& array_like) {
    py::array_t<double, py::array::c_style | py::array::forcecast> a(array_like);
    return std::vector<double>(a.data(), a.data() + a.size());
}

// cblas_dgemv of numpy's OpenBLAS (64-bit integers): order, trans, m, n, alpha, A, lda, x, incx, beta, y, incy
using Gemv = void (*)(int, int, std::int64_t, std::int64_t, double, const double*, std::int64_t, const double*,
                      std::int64_t, double, double*, std::int64_t);
constexpr int kRowMajor = 101, kTrans = 112;

// The MLP h -> tanh(h W_0 + b_0) -> ... -> h W_L + b_L with numpy's own kernels (see the header): the
// products and sums here, np.tanh called on numpy arrays (its SIMD loops are registered with numpy's
// ArrayMethod machinery, not reachable as a plain function), into buffers allocated once.
class Mlp {
  public:
    Mlp(const py::list& layers, std::uintptr_t gemv, const py::object& tanh_ufunc)
        : gemv_(reinterpret_cast<Gemv>(gemv)), tanh_(tanh_ufunc) {
        for (const auto& layer : layers) {
            py::tuple wb = layer.cast<py::tuple>();
            py::array W = wb[0].cast<py::array>(), b = wb[1].cast<py::array>();
            if (W.ndim() != 2 || b.ndim() != 1 || W.dtype().kind() != 'f' || W.itemsize() != 8 ||
                b.itemsize() != 8 || W.strides(1) != 8 || W.strides(0) != 8 * W.shape(1) || b.strides(0) != 8 ||
                b.shape(0) != W.shape(1))
                throw std::invalid_argument("layers must be C-contiguous float64 (W (in, out), b (out,)) views");
            rows_.push_back(W.shape(0));
            cols_.push_back(W.shape(1));
            W_.push_back(static_cast<const double*>(W.data()));
            b_.push_back(static_cast<const double*>(b.data()));
            keep_.push_back(W);
            keep_.push_back(b);
            y_.emplace_back(W.shape(1));
            t_.emplace_back(W.shape(1));
        }
        if (rows_.empty()) throw std::invalid_argument("layers is empty");
    }
    // out (last layer's width) = the MLP of in (first layer's rows)
    void operator()(const double* in, double* out) {
        const double* h = in;
        const size_t last = W_.size() - 1;
        for (size_t l = 0; l <= last; ++l) {
            double* y = y_[l].mutable_data();
            // numpy's matmul, vector @ C-contiguous matrix: cblas_dgemv(RowMajor, Trans, in, out, 1, W, out, h, 1, 0, y, 1)
            gemv_(kRowMajor, kTrans, rows_[l], cols_[l], 1.0, W_[l], cols_[l], h, 1, 0.0, y, 1);
            for (std::int64_t j = 0; j < cols_[l]; ++j) y[j] = y[j] + b_[l][j];  // + b
            if (l < last) {
                tanh_(y_[l], t_[l]);  // np.tanh(y, out=t)
                h = t_[l].data();
            } else {
                std::copy(y, y + cols_[l], out);
            }
        }
    }
    std::int64_t inputs() const { return rows_.front(); }
    std::int64_t outputs() const { return cols_.back(); }

  private:
    Gemv gemv_;
    py::object tanh_;
    std::vector<std::int64_t> rows_, cols_;
    std::vector<const double*> W_, b_;
    std::vector<py::array> keep_;  // the arrays the pointers point into
    std::vector<py::array_t<double>> y_, t_;
};

// The policy: an Mlp (compiled) or any Python callable obs -> action (numpy).
struct Policy {
    Mlp* mlp = nullptr;
    py::object fn;
    explicit Policy(const py::object& p) : fn(p) {
        if (py::isinstance<Mlp>(p)) mlp = p.cast<Mlp*>();
    }
    // action (n values) for obs (a float64 array of the observation)
    void operator()(const py::array_t<double>& obs, double* a, int n) {
        if (mlp != nullptr) {
            (*mlp)(obs.data(), a);
            return;
        }
        std::vector<double> out = as_vector(fn(obs));
        for (int j = 0; j < n; ++j) a[j] = out[j];
    }
};

// What every episode of a biped task shares, in this Box2D copy (built once per task and process by
// compiled_box2d): gymnasium's terrain fixtures and the hull's, legs' and lower legs' fixtures, copied
// from pybox2d's definitions, and the lidar's world: the terrain alone, one static body per fixture in
// gymnasium's order, as lean_bipeds._recipe builds it (never stepped; ray casts read it).
class BipedParts {
  public:
    BipedParts(const py::list& terrain, const py::handle& hull, const py::handle& leg, const py::handle& lower)
        : hull_(hull), leg_(leg), lower_(lower), lidar_world_(new b2World(b2Vec2(0.0f, -10.0f))) {
        for (const auto& fd : terrain) terrain_.push_back(std::make_unique<FixtureCopy>(fd));
        b2BodyDef static_def;
        for (const auto& f : terrain_) lidar_world_->CreateBody(&static_def)->CreateFixture(&f->def);
    }
    const std::vector<std::unique_ptr<FixtureCopy>>& terrain() const { return terrain_; }
    const b2FixtureDef* hull() const { return &hull_.def; }
    const b2FixtureDef* leg() const { return &leg_.def; }
    const b2FixtureDef* lower() const { return &lower_.def; }
    b2World* lidar_world() const { return lidar_world_.get(); }
    size_t fixtures() const { return terrain_.size(); }

  private:
    std::vector<std::unique_ptr<FixtureCopy>> terrain_;
    FixtureCopy hull_, leg_, lower_;
    std::unique_ptr<b2World> lidar_world_;
};

struct Biped {
    // the episode's world, bodies and joints (BipedWorld's), and the lidar's world (BipedParts')
    b2World* world;
    b2World* lidar_world;
    b2Body* hull;
    b2Body* ball;  // nullptr for the Walker
    b2Body* traced;
    b2RevoluteJoint* joints[4];
    // gymnasium's constants and the task's options
    double dt, fps, hip, knee, torque, vx_scale, vy_scale;
    int vel_iters, pos_iters;
    std::vector<std::pair<double, double>> rays;
    bool normalise;
    double obs_scale;
    std::vector<std::pair<double, double>> limits;
    int obs_dim;

    Lidar lidar;
    BipedContacts contacts;

    void speeds(double out[4]) const {
        for (int j = 0; j < 4; ++j) out[j] = joints[j]->GetJointSpeed();
    }

    void motors(const double a[4]) {
        for (int j = 0; j < 4; ++j) {
            double m = std::fabs(a[j]);
            joints[j]->SetMotorSpeed(static_cast<float32>((j % 2 == 0 ? hip : knee) * sign(a[j])));
            joints[j]->SetMaxMotorTorque(static_cast<float32>(torque * (m < 1.0 ? m : 1.0)));
        }
    }

    void step() { world->Step(static_cast<float32>(dt), vel_iters, pos_iters); }

    // gymnasium's 24 state values (rounded to float32) followed by the task's external values
    // (normalised or scaled, float64): BipedTask.observation(LeanBiped._state(speeds), external).
    py::array_t<double> observation(const double s[4]) {
        const b2Vec2& vel = hull->GetLinearVelocity();
        const b2Vec2& pos = hull->GetPosition();
        double px = pos.x, py = pos.y;
        double state[24];
        state[0] = static_cast<float>(static_cast<double>(hull->GetAngle()));
        state[1] = static_cast<float>(2.0 * static_cast<double>(hull->GetAngularVelocity()) / fps);
        state[2] = static_cast<float>(0.3 * static_cast<double>(vel.x) * vx_scale / fps);
        state[3] = static_cast<float>(0.3 * static_cast<double>(vel.y) * vy_scale / fps);
        state[4] = static_cast<float>(static_cast<double>(joints[0]->GetJointAngle()));
        state[5] = static_cast<float>(s[0] / hip);
        state[6] = static_cast<float>(static_cast<double>(joints[1]->GetJointAngle()) + 1.0);
        state[7] = static_cast<float>(s[1] / knee);
        state[8] = contacts.ground[0] ? 1.0f : 0.0f;
        state[9] = static_cast<float>(static_cast<double>(joints[2]->GetJointAngle()));
        state[10] = static_cast<float>(s[2] / hip);
        state[11] = static_cast<float>(static_cast<double>(joints[3]->GetJointAngle()) + 1.0);
        state[12] = static_cast<float>(s[3] / knee);
        state[13] = contacts.ground[1] ? 1.0f : 0.0f;
        b2Vec2 p1(static_cast<float32>(px), static_cast<float32>(py));
        for (int i = 0; i < 10; ++i) {
            lidar.fraction = 1.0f;
            b2Vec2 p2(static_cast<float32>(px + rays[i].first), static_cast<float32>(py - rays[i].second));
            lidar_world->RayCast(&lidar, p1, p2);
            state[14 + i] = lidar.fraction;
        }
        std::vector<double> external = {px, py};
        if (ball != nullptr) {
            const b2Vec2& bp = ball->GetPosition();
            const b2Vec2& bv = ball->GetLinearVelocity();
            external.insert(external.end(), {static_cast<double>(bp.x), static_cast<double>(bp.y),
                                             static_cast<double>(bv.x), static_cast<double>(bv.y)});
        }
        if (normalise) {
            for (size_t i = 0; i < limits.size(); ++i)
                external[i] = (external[i] - limits[i].first) / (limits[i].second - limits[i].first);
        } else {
            for (size_t i = 0; i < limits.size(); ++i) external[i] = obs_scale * external[i];
        }
        py::array_t<double> obs(obs_dim);
        double* o = obs.mutable_data();
        for (int i = 0; i < 24; ++i) o[i] = state[i];
        for (size_t i = 0; i < external.size(); ++i) o[24 + i] = external[i];
        return obs;
    }

    // the policy's action for obs: false if it is not finite (the reference's left-to-right sum)
    static bool act(Policy& policy, const py::array_t<double>& obs, double a[4]) {
        policy(obs, a, 4);
        return std::isfinite(((a[0] + a[1]) + a[2]) + a[3]);
    }

    static double abs_change(const double s[4], const double p[4]) {
        return ((std::fabs(s[0] - p[0]) + std::fabs(s[1] - p[1])) + std::fabs(s[2] - p[2])) + std::fabs(s[3] - p[3]);
    }

    py::tuple point() const {
        const b2Vec2& p = traced->GetPosition();
        return py::make_tuple(static_cast<double>(p.x), static_cast<double>(p.y));
    }
};

// The constants of a biped episode (the bodies come from build_biped).
Biped make_biped(const py::dict& k, const BipedParts& parts) {
    Biped b;
    b.lidar_world = parts.lidar_world();
    b.ball = nullptr;
    b.dt = k["dt"].cast<double>();
    b.fps = k["fps"].cast<double>();
    b.hip = k["hip"].cast<double>();
    b.knee = k["knee"].cast<double>();
    b.torque = k["torque"].cast<double>();
    b.vx_scale = k["vx_scale"].cast<double>();
    b.vy_scale = k["vy_scale"].cast<double>();
    b.vel_iters = k["vel_iters"].cast<int>();
    b.pos_iters = k["pos_iters"].cast<int>();
    b.rays = k["rays"].cast<std::vector<std::pair<double, double>>>();
    b.normalise = k["normalise"].cast<bool>();
    b.obs_scale = k["obs_scale"].cast<double>();
    b.limits = k["limits"].cast<std::vector<std::pair<double, double>>>();
    b.obs_dim = k["obs_dim"].cast<int>();
    if (b.rays.size() != 10) throw std::invalid_argument("rays must hold the 10 lidar offsets");
    return b;
}

// The world of a biped episode, built with the Box2D calls LeanBiped._build, BipedTask.set_start and
// KickerTask.add_bodies make through pybox2d, in their order and with their arguments: gymnasium's
// terrain fixtures (one static body each), the hull and its random force, the legs and joints, gymnasium's
// zero-action step, the move to the start, the Kicker's filters and ball, the push, the settling step.
// Owned here: deleted when the episode ends.
struct BipedWorld {
    b2World* world = nullptr;
    b2Body* hull = nullptr;
    b2Body* legs[4] = {nullptr, nullptr, nullptr, nullptr};
    b2RevoluteJoint* joints[4] = {nullptr, nullptr, nullptr, nullptr};
    b2Body* ball = nullptr;
    b2CircleShape ball_shape;
    ~BipedWorld() {
        if (world != nullptr) world->SetContactListener(nullptr);
        delete world;
    }
};

void build_biped(const py::dict& k, const BipedParts& parts, BipedWorld& w, Biped& b) {
    const double init_x = k["init_x"].cast<double>(), init_y = k["init_y"].cast<double>();
    const double leg_h = k["leg_h"].cast<double>(), leg_down = k["leg_down"].cast<double>();
    w.world = new b2World(b2Vec2(0.0f, -10.0f));  // pybox2d's b2World(): gravity (0, -10), allowSleeping True
    w.world->SetAllowSleeping(true);
    b2BodyDef terrain_def;  // static, at the origin
    for (const auto& f : parts.terrain()) w.world->CreateBody(&terrain_def)->CreateFixture(&f->def);
    b2BodyDef hull_def;
    hull_def.type = b2_dynamicBody;
    hull_def.position.Set(static_cast<float32>(init_x), static_cast<float32>(init_y));
    w.hull = w.world->CreateBody(&hull_def);
    w.hull->CreateFixture(parts.hull());
    w.hull->ApplyForceToCenter(b2Vec2(static_cast<float32>(k["force"].cast<double>()), 0.0f), true);
    const b2FixtureDef* leg_fd = parts.leg();
    const b2FixtureDef* lower_fd = parts.lower();
    const double torque = k["torque"].cast<double>();
    int n = 0;
    for (int i : {-1, +1}) {
        b2BodyDef leg_def;
        leg_def.type = b2_dynamicBody;
        leg_def.position.Set(static_cast<float32>(init_x), static_cast<float32>(init_y - leg_h / 2 - leg_down));
        leg_def.angle = static_cast<float32>(i * 0.05);
        b2Body* leg = w.world->CreateBody(&leg_def);
        leg->CreateFixture(leg_fd);
        b2RevoluteJointDef hip;  // pybox2d's revoluteJointDef(**kwargs): bodies first, then the fields
        hip.bodyA = w.hull;
        hip.bodyB = leg;
        hip.localAnchorA.Set(0.0f, static_cast<float32>(leg_down));
        hip.localAnchorB.Set(0.0f, static_cast<float32>(leg_h / 2));
        hip.enableMotor = true;
        hip.enableLimit = true;
        hip.maxMotorTorque = static_cast<float32>(torque);
        hip.motorSpeed = static_cast<float32>(i);
        hip.lowerAngle = static_cast<float32>(-0.8);
        hip.upperAngle = static_cast<float32>(1.1);
        hip.referenceAngle = static_cast<float32>(static_cast<double>(leg->GetAngle()) - w.hull->GetAngle());
        w.joints[n] = static_cast<b2RevoluteJoint*>(w.world->CreateJoint(&hip));
        w.legs[n++] = leg;
        b2BodyDef lower_def;
        lower_def.type = b2_dynamicBody;
        lower_def.position.Set(static_cast<float32>(init_x),
                               static_cast<float32>(init_y - leg_h * 3 / 2 - leg_down));
        lower_def.angle = static_cast<float32>(i * 0.05);
        b2Body* lower = w.world->CreateBody(&lower_def);
        lower->CreateFixture(lower_fd);
        b2RevoluteJointDef knee;
        knee.bodyA = leg;
        knee.bodyB = lower;
        knee.localAnchorA.Set(0.0f, static_cast<float32>(-leg_h / 2));
        knee.localAnchorB.Set(0.0f, static_cast<float32>(leg_h / 2));
        knee.enableMotor = true;
        knee.enableLimit = true;
        knee.maxMotorTorque = static_cast<float32>(torque);
        knee.motorSpeed = 1.0f;
        knee.lowerAngle = static_cast<float32>(-1.6);
        knee.upperAngle = static_cast<float32>(-0.1);
        knee.referenceAngle = static_cast<float32>(static_cast<double>(lower->GetAngle()) - leg->GetAngle());
        w.joints[n] = static_cast<b2RevoluteJoint*>(w.world->CreateJoint(&knee));
        w.legs[n++] = lower;
    }
    b.world = w.world;
    b.hull = w.hull;
    for (int j = 0; j < 4; ++j) b.joints[j] = w.joints[j];
    b.contacts.hull = w.hull;
    b.contacts.lower[0] = w.legs[1];
    b.contacts.lower[1] = w.legs[3];
    w.world->SetContactListener(&b.contacts);
    const double zero[4] = {0.0, 0.0, 0.0, 0.0};
    b.motors(zero);  // gymnasium's reset ends with one zero-action step
    b.step();
    // BipedTask.set_start: the walker moved to the start, at rest
    const double dx = k["start_x"].cast<double>() - w.hull->GetPosition().x;
    const double dy = k["ground_at_start"].cast<double>() + k["start_y_offset"].cast<double>() - w.hull->GetPosition().y;
    b2Body* walker[5] = {w.hull, w.legs[0], w.legs[1], w.legs[2], w.legs[3]};
    for (b2Body* body : walker) {
        const double x = body->GetPosition().x, y = body->GetPosition().y;
        body->SetTransform(b2Vec2(static_cast<float32>(x + dx), static_cast<float32>(y + dy)), body->GetAngle());
        body->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
        body->SetAngularVelocity(0.0f);
    }
    if (k["kicker"].cast<bool>()) {  // KickerTask.add_bodies
        b2Filter filter;
        filter.categoryBits = 0x0002;
        filter.maskBits = 0x0005;
        filter.groupIndex = 0;
        for (b2Body* body : walker)
            for (b2Fixture* f = body->GetFixtureList(); f != nullptr; f = f->GetNext()) f->SetFilterData(filter);
        py::tuple start = k["ball_start"].cast<py::tuple>();
        b2BodyDef ball_def;
        ball_def.type = b2_dynamicBody;
        ball_def.position.Set(static_cast<float32>(start[0].cast<double>()), static_cast<float32>(start[1].cast<double>()));
        ball_def.linearDamping = 1.0f;
        w.ball = w.world->CreateBody(&ball_def);
        w.ball_shape.m_radius = static_cast<float32>(1.0 / 3.0);
        b2FixtureDef ball_fd;
        ball_fd.shape = &w.ball_shape;
        ball_fd.density = static_cast<float32>(0.5);
        ball_fd.friction = static_cast<float32>(0.1);
        ball_fd.restitution = static_cast<float32>(0.7);
        ball_fd.filter.categoryBits = 0x0004;
        ball_fd.filter.maskBits = 0x0003;
        w.ball->CreateFixture(&ball_fd);
        b.ball = w.ball;
    }
    const double push = k["push"].cast<double>();
    if (push != 0.0) w.hull->ApplyForceToCenter(b2Vec2(static_cast<float32>(push), 0.0f), true);
    b.contacts.ground[0] = b.contacts.ground[1] = false;
    b.contacts.game_over = false;
    b.motors(zero);  // the settling step; its observation is the first one the policy sees
    b.step();
    b.traced = k["kicker"].cast<bool>() ? w.ball : w.hull;
}

// LeanWalker.episode after _build: returns (ok, values, accel, length, trace); ok False = a non-finite action.
py::tuple walker_episode(const py::dict& k, const BipedParts& parts, const py::object& policy_object, int max_steps, bool keep_trace,
                         int trace_every, double terrain_end_x) {
    Biped w = make_biped(k, parts);
    BipedWorld world;
    build_biped(k, parts, world, w);
    Policy policy(policy_object);
    double prev[4], speeds[4], a[4];
    w.speeds(prev);
    py::array_t<double> obs = w.observation(prev);
    py::list trace;
    if (keep_trace) trace.append(w.point());
    double sum_y = 0.0, accel = 0.0;
    long left = 0, right = 0, n = 0;
    int length = 0;
    for (int t = 0; t < max_steps; ++t) {
        if (!Biped::act(policy, obs, a)) return py::make_tuple(false, py::none(), 0.0, 0, py::none());
        w.motors(a);
        w.step();
        w.speeds(speeds);
        const b2Vec2& pos = w.hull->GetPosition();
        double px = pos.x, py = pos.y;
        length = t + 1;
        sum_y += py;  // Gait.add
        left += w.contacts.ground[0];
        right += w.contacts.ground[1];
        n += 1;
        const b2Vec2& vel = w.hull->GetLinearVelocity();
        double vx = vel.x, vy = vel.y;
        bool terminated = w.contacts.game_over || px < 0 || px > terrain_end_x ||
                          (vx * vx + vy * vy <= 2.5e-7 && length > 1);  // WalkerTask.stands_still
        accel += Biped::abs_change(speeds, prev);
        for (int j = 0; j < 4; ++j) prev[j] = speeds[j];
        if (keep_trace && length % trace_every == 0) trace.append(w.point());
        if (terminated || length == max_steps) break;
        obs = w.observation(speeds);
    }
    double m = static_cast<double>(n > 1 ? n : 1);
    std::vector<double> values = {sum_y / m, static_cast<double>(w.hull->GetPosition().x),
                                  static_cast<double>(left) / m, static_cast<double>(right) / m};
    if (keep_trace) trace.append(w.point());
    return py::make_tuple(true, values, accel, length, trace);
}

// LeanKicker.episode after _build.
py::tuple kicker_episode(const py::dict& k, const BipedParts& parts, const py::object& policy_object, int max_steps, int act_steps,
                         bool keep_trace, int trace_every, double x0, double y0, double kick_speed) {
    Biped w = make_biped(k, parts);
    BipedWorld world;
    build_biped(k, parts, world, w);
    Policy policy(policy_object);
    Hypot hypot;
    double prev[4], speeds[4], a[4];
    const double zero[4] = {0.0, 0.0, 0.0, 0.0};
    w.speeds(prev);
    py::array_t<double> obs = w.observation(prev);
    py::list trace;
    if (keep_trace) trace.append(w.point());
    double max_y = w.ball->GetPosition().y;  // BallFlight
    bool kicked = false;
    double accel = 0.0;
    int length = 0;
    for (int t = 0; t < max_steps; ++t) {
        if (t < act_steps) {
            if (!Biped::act(policy, obs, a)) return py::make_tuple(false, py::none(), 0.0, 0, py::none());
            w.motors(a);
        } else {
            if (t == act_steps) w.world->SetContactListener(nullptr);  // nothing reads the flags any more
            w.motors(zero);
        }
        w.step();
        w.speeds(speeds);
        const b2Vec2& pos = w.ball->GetPosition();
        const b2Vec2& vel = w.ball->GetLinearVelocity();
        double bx = pos.x, by = pos.y, vx = vel.x, vy = vel.y;
        length = t + 1;
        if (by > max_y) max_y = by;  // BallFlight.add
        if (vy > kick_speed) kicked = true;
        bool terminated = false;  // KickerTask.kick_is_over
        if (length > act_steps) {
            bool landed = kicked && vy <= 0.0 && by <= y0 + 1e-3;
            bool moved = std::fabs(bx - x0) > 1e-5;
            bool stopped = false;
            if (std::fabs(vx) <= 0.25) {
                if (moved) {
                    stopped = true;
                } else {
                    const b2Vec2& hv = w.hull->GetLinearVelocity();
                    stopped = hypot(hv.x, hv.y) <= 0.05;
                }
            }
            terminated = stopped || landed;
        }
        accel += Biped::abs_change(speeds, prev);
        for (int j = 0; j < 4; ++j) prev[j] = speeds[j];
        if (keep_trace && length % trace_every == 0) trace.append(w.point());
        if (terminated || length == max_steps) break;
        if (length < act_steps) obs = w.observation(speeds);
    }
    std::vector<double> values = {max_y, static_cast<double>(w.ball->GetPosition().x)};
    if (keep_trace) trace.append(w.point());
    return py::make_tuple(true, values, accel, length, trace);
}

// The 2D-Striker's wall listener (striker2d_task._WallListener, verbatim: `other` is fixture A's body).
struct WallContacts : b2ContactListener {
    b2Body* puck = nullptr;
    b2Body* walls[4] = {nullptr, nullptr, nullptr, nullptr};
    std::vector<int> hits;
    void BeginContact(b2Contact* c) override {
        b2Body* a = c->GetFixtureA()->GetBody();
        b2Body* b = c->GetFixtureB()->GetBody();
        if (puck == a || puck == b) {
            b2Body* other = a;  // pybox2d's `a is arena.puck` is never true: fresh proxies
            for (int i = 0; i < 4; ++i)
                if (walls[i] == other) {
                    hits.push_back(i);
                    break;
                }
        }
    }
};

// The 2D-Striker's arena in its start state, built with the Box2D calls striker2d_task.Arena makes through
// pybox2d, in their order and with their arguments: a world without gravity, the four walls (S, E, N, W;
// static boxes), the puck (a bullet circle), the striker (a box). Owned here: deleted when the episode ends.
struct StrikerArena {
    std::unique_ptr<b2World> world;
    b2Body* walls[4] = {nullptr, nullptr, nullptr, nullptr};
    b2Body* puck = nullptr;
    b2Body* striker = nullptr;
    ~StrikerArena() {
        if (world) world->SetContactListener(nullptr);
    }
};

void build_arena(const py::dict& k, StrikerArena& arena, b2ContactListener* listener) {
    auto f = [](double x) { return static_cast<float32>(x); };
    const double width = k["width"].cast<double>(), half = width / 2;
    const auto puck_start = k["puck_start"].cast<std::pair<double, double>>();
    const auto striker_start = k["striker_start"].cast<std::pair<double, double>>();
    arena.world = std::make_unique<b2World>(b2Vec2(0.0f, 0.0f));  // b2World(gravity=(0, 0)), allowSleeping True
    arena.world->SetAllowSleeping(true);
    arena.world->SetContactListener(listener);
    const double walls[4][4] = {{half, 0.5, half, 0.5}, {width - 0.5, half, 0.5, half},  // S, E: position, half sizes
                                {half, width - 0.5, half, 0.5}, {0.5, half, 0.5, half}};  // N, W
    for (int i = 0; i < 4; ++i) {
        b2BodyDef def;  // CreateStaticBody(position=...)
        def.position.Set(f(walls[i][0]), f(walls[i][1]));
        arena.walls[i] = arena.world->CreateBody(&def);
        b2PolygonShape box;
        box.SetAsBox(f(walls[i][2]), f(walls[i][3]));
        b2FixtureDef fd;
        fd.shape = &box;
        fd.friction = f(0.1);
        fd.restitution = f(0.0);
        arena.walls[i]->CreateFixture(&fd);
    }
    b2BodyDef puck_def;
    puck_def.type = b2_dynamicBody;
    puck_def.position.Set(f(puck_start.first), f(puck_start.second));
    puck_def.linearDamping = f(0.05);
    puck_def.bullet = true;
    arena.puck = arena.world->CreateBody(&puck_def);
    b2CircleShape circle;
    circle.m_radius = f(2.5);
    b2FixtureDef puck_fd;
    puck_fd.shape = &circle;
    puck_fd.density = f(5.0);
    puck_fd.friction = f(0.9);
    puck_fd.restitution = f(0.1);
    arena.puck->CreateFixture(&puck_fd);
    b2BodyDef striker_def;
    striker_def.type = b2_dynamicBody;
    striker_def.position.Set(f(striker_start.first), f(striker_start.second));
    striker_def.angle = f(0.0);
    striker_def.linearDamping = f(0.05);
    striker_def.angularDamping = f(0.5);
    arena.striker = arena.world->CreateBody(&striker_def);
    b2PolygonShape striker_box;
    striker_box.SetAsBox(f(5.0), f(2.5));
    b2FixtureDef striker_fd;
    striker_fd.shape = &striker_box;
    striker_fd.density = f(5.0);
    striker_fd.friction = f(0.1);
    arena.striker->CreateFixture(&striker_fd);
}

// LeanStriker2D.episode: returns (ok, wall_hits, accel, length, trace, final puck (x, y) in table units).
py::tuple striker2d_episode(const py::dict& k, const py::object& policy_object, int max_steps, int act_steps,
                            bool keep_trace, int trace_every) {
    Policy policy(policy_object);
    WallContacts contacts;
    StrikerArena arena;
    build_arena(k, arena, &contacts);
    b2World* world = arena.world.get();
    b2Body* striker = arena.striker;
    b2Body* puck = arena.puck;
    const double dt = k["dt"].cast<double>();
    const double scale[3] = {k["su"].cast<double>(), k["sv"].cast<double>(), k["sw"].cast<double>()};
    const double x0 = k["x0"].cast<double>(), y0 = k["y0"].cast<double>();
    Hypot hypot;
    contacts.puck = puck;
    for (int i = 0; i < 4; ++i) contacts.walls[i] = arena.walls[i];
    auto table = [](double x, double y, double& tx, double& ty) {  // table_xy
        tx = (x - 50.0) / 50.0;
        ty = (y - 25.0) / 50.0;
    };
    auto observation = [&]() {
        double sx, sy, px, py;
        table(striker->GetPosition().x, striker->GetPosition().y, sx, sy);
        table(puck->GetPosition().x, puck->GetPosition().y, px, py);
        const b2Vec2& sv = striker->GetLinearVelocity();
        const b2Vec2& pv = puck->GetLinearVelocity();
        py::array_t<double> obs(14);
        double* o = obs.mutable_data();
        const double v[14] = {sx, sy, striker->GetAngle(), px, py, sv.x, sv.y, striker->GetAngularVelocity(),
                              pv.x, pv.y, py + 0.5, 1.0 - px, 1.5 - py, px + 1.0};
        for (int i = 0; i < 14; ++i) o[i] = v[i];
        return obs;
    };
    auto speeds_now = [&](double s[3]) {
        s[0] = striker->GetLinearVelocity().x;
        s[1] = striker->GetLinearVelocity().y;
        s[2] = striker->GetAngularVelocity();
    };
    auto point = [&]() {
        double tx, ty;
        table(puck->GetPosition().x, puck->GetPosition().y, tx, ty);
        return py::make_tuple(tx, ty);
    };
    py::array_t<double> obs = observation();
    double prev[3], speeds[3];
    speeds_now(prev);
    py::list trace;
    if (keep_trace) trace.append(point());
    double accel = 0.0;
    int length = 0;
    for (int t = 0; t < max_steps; ++t) {
        double cmd[3] = {0.0, 0.0, 0.0};  // STOP
        if (t < act_steps) {
            double a[3];
            policy(obs, a, 3);
            if (!std::isfinite((a[0] + a[1]) + a[2])) return py::make_tuple(false, py::none(), 0.0, 0, py::none(), py::none());
            for (int i = 0; i < 3; ++i)  // Striker2DTask.command
                cmd[i] = (a[i] < -1.0 ? -1.0 : (a[i] > 1.0 ? 1.0 : a[i])) * scale[i];
        }
        striker->SetLinearVelocity(b2Vec2(static_cast<float32>(cmd[0]), static_cast<float32>(cmd[1])));  // advance
        striker->SetAngularVelocity(static_cast<float32>(cmd[2]));
        world->Step(static_cast<float32>(dt), 10, 10);
        length = t + 1;
        bool terminated = false;  // Arena.puck_stopped
        const b2Vec2& pv = puck->GetLinearVelocity();
        if (hypot(pv.x, pv.y) <= 0.009) {
            const b2Vec2& pp = puck->GetPosition();
            bool moved = hypot(static_cast<double>(pp.x) - x0, static_cast<double>(pp.y) - y0) > 1e-6;
            terminated = moved || (std::fabs(cmd[0]) + std::fabs(cmd[1])) + std::fabs(cmd[2]) <= 0.009;
        }
        speeds_now(speeds);
        accel += (std::fabs(speeds[0] - prev[0]) + std::fabs(speeds[1] - prev[1])) + std::fabs(speeds[2] - prev[2]);
        for (int i = 0; i < 3; ++i) prev[i] = speeds[i];
        if (keep_trace && length % trace_every == 0) trace.append(point());
        if (terminated || length == max_steps) break;
        if (length < act_steps) obs = observation();
    }
    if (keep_trace) trace.append(point());
    return py::make_tuple(true, contacts.hits, accel, length, trace, point());
}

}  // namespace

PYBIND11_MODULE(_box2d_episodes, m) {
    m.doc() = "Episode loops of the Box2D tasks on this extension's own Box2D (see thesislib.envs.compiled_box2d).";
    // A failed b2Assert has set Python's AssertionError (b2Settings.h) and thrown: raise that error, as
    // pybox2d's wrappers do.
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const b2AssertException&) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_AssertionError, "Box2D assertion failed");
        }
    });
    m.attr("BOX2D_VERSION") = py::make_tuple(b2_version.major, b2_version.minor, b2_version.revision);
    py::class_<Mlp>(m, "Mlp", "The policy MLP with numpy's own kernels: Mlp(layers, gemv_address, np.tanh).")
        .def(py::init<const py::list&, std::uintptr_t, const py::object&>())
        .def("__call__", [](Mlp& mlp, const py::array_t<double, py::array::c_style | py::array::forcecast>& x) {
            if (x.ndim() != 1 || x.shape(0) != mlp.inputs()) throw std::invalid_argument("x must be (inputs,)");
            py::array_t<double> out(mlp.outputs());
            mlp(x.data(), out.mutable_data());
            return out;
        });
    py::class_<BipedParts>(m, "BipedParts",
                           "A biped task's fixtures and lidar world in this Box2D copy: BipedParts(terrain, hull, leg, lower).")
        .def(py::init<const py::list&, const py::handle&, const py::handle&, const py::handle&>())
        .def_property_readonly("fixtures", &BipedParts::fixtures);
    m.def("walker_episode", &walker_episode);
    m.def("kicker_episode", &kicker_episode);
    m.def("striker2d_episode", &striker2d_episode);
}
