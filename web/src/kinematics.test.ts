import { describe, expect, it } from 'vitest';
import { armJoints, armJointValues, compose, inverse, jointValue, qaxis, qrot, transformPoint } from './kinematics';
import type { Pose, SceneJoint } from './protocol';

const joint = (over: Partial<SceneJoint>): SceneJoint => ({
  name: 'j', type: 'revolute', parent_link: 0, child_link: 1,
  parent_T_joint: { p: [0, 0, 0.3], q: qaxis([1, 0, 0], 0.4) }, axis: [0, 0, 1], lower: -3, upper: 3, dof: 0, ...over,
});

describe('pose algebra', () => {
  it('rotates and composes like rigid motions', () => {
    const r = qrot(qaxis([0, 0, 1], Math.PI / 2), [1, 0, 0]);
    expect(r[0]).toBeCloseTo(0, 12);
    expect(r[1]).toBeCloseTo(1, 12);
    const a: Pose = { p: [1, 2, 3], q: qaxis([0.3, -0.2, 1], 0.7) };
    const id = compose(a, inverse(a));
    id.p.forEach((x) => expect(x).toBeCloseTo(0, 12));
    expect(Math.abs(id.q[0])).toBeCloseTo(1, 12);
    const p = transformPoint(a, [0.1, 0, 0]);
    expect(Math.hypot(p[0] - 1, p[1] - 2, p[2] - 3)).toBeCloseTo(0.1, 12);
  });
});

describe('joint values from link poses', () => {
  const parent: Pose = { p: [0.2, -0.1, 0.5], q: qaxis([1, 1, 0], 0.9) };
  it('recovers a revolute angle, its sign, and angles past 90 degrees', () => {
    for (const q of [-2.5, -0.3, 0, 0.7, 1.9, 3.0]) {
      const j = joint({ axis: [0, 1, 1] });
      const child = compose(compose(parent, j.parent_T_joint), { p: [0, 0, 0], q: qaxis(j.axis, q) });
      expect(jointValue(j, parent, child)).toBeCloseTo(q, 9);
    }
  });
  it('recovers a prismatic offset and gives NaN for a fixed joint', () => {
    const j = joint({ type: 'prismatic', axis: [0, 0, 2] });
    const child = compose(compose(parent, j.parent_T_joint), { p: [0, 0, 0.042], q: [1, 0, 0, 0] });
    expect(jointValue(j, parent, child)).toBeCloseTo(0.042, 12);
    expect(jointValue(joint({ type: 'fixed' }), parent, child)).toBeNaN();
  });
  it('takes the arm as the movable joints that are not finger joints', () => {
    const joints = [joint({ name: 'a1' }), joint({ name: 'f1', child_link: 2 }), joint({ name: 'mount', type: 'fixed' })];
    const arm = armJoints(joints, ['f1']);
    expect(arm.map((j) => j.name)).toEqual(['a1']);
    const child = compose(compose(parent, arm[0].parent_T_joint), { p: [0, 0, 0], q: qaxis([0, 0, 1], 0.25) });
    expect(armJointValues(arm, [parent, child])[0]).toBeCloseTo(0.25, 9);
    expect(armJointValues(arm, [parent])[0]).toBeNaN();
    // A link that was not sent (identity pose at the origin) gives no angle.
    expect(armJointValues(arm, [parent, { p: [0, 0, 0], q: [1, 0, 0, 0] }])[0]).toBeNaN();
  });
});
