"""Numbering shared by the builder, the loader and the kernels.

Joint and geom type codes follow MuJoCo's (mjtJoint, mjtGeom) so that models can be compared
field by field. The model is uploaded to the device as a few packed arrays per entity
(``body_i`` ints, ``body_f`` floats, ...); the column constants below name their columns. They
are plain Python ints, so Taichi treats them as compile-time constants.
"""

# joint types (mjtJoint)
JNT_FREE, JNT_BALL, JNT_SLIDE, JNT_HINGE = 0, 1, 2, 3
JNT_NQ = {JNT_FREE: 7, JNT_BALL: 4, JNT_SLIDE: 1, JNT_HINGE: 1}
JNT_NV = {JNT_FREE: 6, JNT_BALL: 3, JNT_SLIDE: 1, JNT_HINGE: 1}

# geom types (mjtGeom)
GEOM_PLANE, GEOM_SPHERE, GEOM_CAPSULE, GEOM_ELLIPSOID, GEOM_CYLINDER, GEOM_BOX, GEOM_MESH = 0, 2, 3, 4, 5, 6, 7
GEOM_NAMES = {"plane": GEOM_PLANE, "sphere": GEOM_SPHERE, "capsule": GEOM_CAPSULE,
              "ellipsoid": GEOM_ELLIPSOID, "cylinder": GEOM_CYLINDER, "box": GEOM_BOX, "mesh": GEOM_MESH}

# actuator kinds: on a joint (motor, PD servo, velocity servo), or a rotor's thrust on a body (no joint)
ACT_MOTOR, ACT_POSITION, ACT_THRUST, ACT_VELOCITY = 0, 1, 2, 3

# contact pair kinds, and how many candidate points (slots) each kind produces
PAIR_PLANE_SPHERE, PAIR_PLANE_CAPSULE, PAIR_PLANE_ELLIPSOID = 0, 1, 2
PAIR_PLANE_CYLINDER, PAIR_PLANE_BOX, PAIR_PLANE_MESH = 3, 4, 5
PAIR_SPHERE_SPHERE, PAIR_SPHERE_CAPSULE, PAIR_CAPSULE_CAPSULE = 6, 7, 8
PAIR_BOX_SPHERE, PAIR_BOX_CAPSULE, PAIR_BOX_BOX = 9, 10, 11
PAIR_SLOTS = {PAIR_PLANE_SPHERE: 1, PAIR_PLANE_CAPSULE: 2, PAIR_PLANE_ELLIPSOID: 1,
              PAIR_PLANE_CYLINDER: 8, PAIR_PLANE_BOX: 8, PAIR_PLANE_MESH: -1,
              PAIR_SPHERE_SPHERE: 1, PAIR_SPHERE_CAPSULE: 1, PAIR_CAPSULE_CAPSULE: 2,
              PAIR_BOX_SPHERE: 1, PAIR_BOX_CAPSULE: 3, PAIR_BOX_BOX: 16}

# body_i columns
BI_PARENT, BI_JNTADR, BI_JNTNUM, BI_DOFADR, BI_DOFNUM, BI_LASTDOF = range(6)
BI_N = 6
# body_f columns: pos(3) quat(4) ipos(3) inertia about COM in body frame (9, row-major) mass(1)
BF_POS, BF_QUAT, BF_IPOS, BF_INERTIA, BF_MASS = 0, 3, 7, 10, 19
BF_N = 20

# jnt_i columns
JI_TYPE, JI_BODY, JI_QPOSADR, JI_DOFADR, JI_LIMITED = range(5)
JI_N = 5
# jnt_f columns: pos(3) axis(3) range(2)
JF_POS, JF_AXIS, JF_LO, JF_HI = 0, 3, 6, 7
JF_N = 8

# dof_i columns
DI_BODY, DI_JNT, DI_PARENT, DI_QPOSADR, DI_DEPTH, DI_NDESC, DI_DESC = range(7)
DI_ANC = 7  # then the dof's DI_DEPTH ancestors, parent first (padded with -1 to the deepest);
# from column dof_i[d, DI_DESC] on (past the ancestors), its DI_NDESC descendants in increasing order
DI_N = 7
# dof_f columns
DF_DAMPING, DF_ARMATURE = range(2)
DF_N = 2

# geom_i columns
GI_TYPE, GI_BODY, GI_CONTYPE, GI_CONAFFINITY, GI_HULLADR, GI_HULLNUM = range(6)
GI_N = 6
# geom_f columns: pos(3) quat(4) size(3) friction(1) rbound(1)
GF_POS, GF_QUAT, GF_SIZE, GF_FRICTION, GF_RBOUND = 0, 3, 7, 10, 11
GF_N = 12

# pair_i columns
PI_KIND, PI_GEOM1, PI_GEOM2, PI_SLOTADR, PI_SLOTNUM, PI_SELF = range(6)
PI_N = 6

# act_i columns (AI_DOF -1 and AI_BODY the body pushed, for a thrust)
AI_TYPE, AI_DOF, AI_CTRLLIMITED, AI_FORCELIMITED, AI_BODY = range(5)
AI_N = 5
# act_f columns: gear (a thrust's k: thrust = k ctrl |ctrl|), ranges, then a thrust's point and
# unit axis in its body's frame and its reaction-torque ratio (torque = -ratio thrust about the axis)
AF_GEAR, AF_CTRLLO, AF_CTRLHI, AF_FORCELO, AF_FORCEHI, AF_SITE, AF_AXIS, AF_TORQUE = 0, 1, 2, 3, 4, 5, 8, 11
AF_N = 12

# range sensors: ray_i columns (the body carrying it), ray_f columns (origin and unit direction in
# that body's frame, the distance reported when nothing is hit nearer)
RAYI_BODY, RAYI_N = 0, 1
RAYF_POS, RAYF_AXIS, RAYF_CUTOFF, RAYF_N = 0, 3, 6, 7

# a world's state in ``failed`` (W,): stepping, diverged (frozen, reported failed), or paused by its
# owner (frozen, its outcome decided; not a failure). Every stage skips a world that is not live.
WORLD_LIVE, WORLD_FAILED, WORLD_PAUSED = 0, 1, 2

# per-world physics parameters (world_f columns); defaults give the model's own physics
WP_GRAVITY, WP_FRICTION, WP_MASS, WP_DAMPING, WP_LIMITS, WP_SELFCOLL = 0, 3, 4, 5, 6, 7
WP_N = 8
# per-world actuator parameters (act_w columns): kp, kv, force-limit scale
AW_KP, AW_KV, AW_FSCALE = range(3)
AW_N = 3

# contact rows: per active contact three rows (normal, two tangents); row_f columns (RF_INV is
# 1 / RF_DIAG: Gauss-Seidel multiplies by it, keeping a division off its critical path)
RF_TARGET, RF_DIAG, RF_LAMBDA, RF_MU, RF_INV = range(5)
RF_N = 5
# active contact record (con_f): point(3) normal(3) separation(1) mu(1)
CF_POINT, CF_NORMAL, CF_SEP, CF_MU = 0, 3, 6, 7
CF_N = 8
# con_i: slot, body1, body2, geom1, geom2
CI_SLOT, CI_BODY1, CI_BODY2, CI_GEOM1, CI_GEOM2 = range(5)
CI_N = 5
