// Small pose algebra for the client (no three.js): quaternions (w, x, y, z) and the joint
// angles that the telemetry's link poses imply. Telemetry carries the finger joints only
// (theta_rad); the arm's joint angles follow from the world poses of each joint's parent and
// child link and the joint's fixed frame: world_T_child = world_T_parent * parent_T_joint * motion(q).

import type { Pose, Quat, SceneJoint, Vec3 } from './protocol';

export const qmul = (a: Quat, b: Quat): Quat => [
  a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
  a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
  a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
  a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
];
export const qconj = (a: Quat): Quat => [a[0], -a[1], -a[2], -a[3]];
export function qrot(q: Quat, v: Vec3): Vec3 {
  const r = qmul(qmul(q, [0, v[0], v[1], v[2]]), qconj(q));
  return [r[1], r[2], r[3]];
}
export const qaxis = (axis: Vec3, angle: number): Quat => {
  const n = Math.hypot(axis[0], axis[1], axis[2]) || 1;
  const s = Math.sin(angle / 2) / n;
  return [Math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s];
};

export function compose(a: Pose, b: Pose): Pose {
  const r = qrot(a.q, b.p);
  return { p: [a.p[0] + r[0], a.p[1] + r[1], a.p[2] + r[2]], q: qmul(a.q, b.q) };
}
export function inverse(a: Pose): Pose {
  const qi = qconj(a.q);
  const r = qrot(qi, a.p);
  return { p: [-r[0], -r[1], -r[2]], q: qi };
}
/// A point given in the frame of `pose`, in the parent frame.
export const transformPoint = (pose: Pose, v: Vec3): Vec3 => {
  const r = qrot(pose.q, v);
  return [pose.p[0] + r[0], pose.p[1] + r[1], pose.p[2] + r[2]];
};

/// The angle (rad) of a revolute joint or the offset (m) of a prismatic one, from the world
/// poses of its parent and child links; NaN for a fixed joint or poses that do not fit the axis.
export function jointValue(joint: SceneJoint, world_T_parent: Pose, world_T_child: Pose): number {
  if (joint.type === 'fixed') return NaN;
  const motion = compose(inverse(compose(world_T_parent, joint.parent_T_joint)), world_T_child);
  const a = joint.axis;
  const n = Math.hypot(a[0], a[1], a[2]);
  if (!(n > 0)) return NaN;
  if (joint.type === 'prismatic') return (motion.p[0] * a[0] + motion.p[1] * a[1] + motion.p[2] * a[2]) / n;
  let q = motion.q;
  if (q[0] < 0) q = [-q[0], -q[1], -q[2], -q[3]];
  const s = (q[1] * a[0] + q[2] * a[1] + q[3] * a[2]) / n;
  return 2 * Math.atan2(s, q[0]);
}

/// The arm joints: the movable joints that are not finger joints, in model order.
export function armJoints(joints: SceneJoint[], fingerJointNames: string[]): SceneJoint[] {
  const fingers = new Set(fingerJointNames);
  return joints.filter((j) => j.type !== 'fixed' && !fingers.has(j.name));
}

/// Every arm joint's value from the link poses of one telemetry frame.
export function armJointValues(arm: SceneJoint[], links: Pose[]): number[] {
  return arm.map((j) => {
    const parent = links[j.parent_link], child = links[j.child_link];
    // A non-root link at exactly the identity pose was not sent (kinematic sessions): no angle.
    const unset = (i: number, p: Pose) => i > 0 && p.p.every((x) => x === 0) && p.q[0] === 1 && p.q[1] === 0 && p.q[2] === 0 && p.q[3] === 0;
    if (!parent || !child || unset(j.parent_link, parent) || unset(j.child_link, child)) return NaN;
    return jointValue(j, parent, child);
  });
}
