// Flat invocation index of a 1-D problem dispatched as a 2-D grid of workgroups (the x count is
// capped at 65535, engine/ops/grid.h splits larger problems over y).
int flat_invocation_index() {
  return int(gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x + gl_GlobalInvocationID.x);
}
