# Every artifact that flows between knoxel's stages, in Kedro's catalog format.
#
# `type` and `filepath` are Kedro's (kedro-datasets classes; filepath is relative to the data
# dir given with --data). Every artifact is versioned: a stage run writes
# <data>/<filepath>/<version>/<file> plus a manifest.json beside it (see knoxel/store/__init__.py).
# `metadata.knoxel` is knoxel's own: the pandera schema a table is checked against (on write
# and on read, see schemas/), what it is, and whether it is evaluation-only (the learner never
# reads those; only the simulator and evaluation do). Which pipeline stage writes an artifact
# is declared by that stage (`outputs` in tasks/<stage>.py); `written_by` names only writers
# outside the pipeline (`import` of a recording, `sweep`).

true_poses:
  type: pandas.ParquetDataset
  filepath: true_poses.parquet
  metadata: {knoxel: {schema: true_poses, evaluation_only: true,
    description: "the simulator's exact object poses at each camera frame of every demonstration"}}

body_states:
  type: pandas.ParquetDataset
  filepath: body_states.parquet
  metadata: {knoxel: {schema: body_states, evaluation_only: true,
    description: "every movable body's pose and joint positions (objects and robot) at each recorded frame, for the camera stage's renders"}}

objects:
  type: pandas.ParquetDataset
  filepath: objects.parquet
  metadata: {knoxel: {written_by: [import], schema: objects,
    description: "what the robot knows or perceives of each object per demonstration"}}

demo_steps:
  type: pandas.ParquetDataset
  filepath: demo_steps.parquet
  metadata: {knoxel: {schema: demo_steps, evaluation_only: true,
    description: "what the demonstrating robot did, as the simulator recorded it"}}

frames:
  type: pandas.ParquetDataset
  filepath: frames.parquet
  metadata: {knoxel: {written_by: [import], schema: frames,
    description: "object positions the camera measured in rendered depth images (vision.model rendered) or true ones plus noise (eq2); an object not perceived in a frame has no row"}}

omus:
  type: pandas.ParquetDataset
  filepath: omus.parquet
  metadata: {knoxel: {schema: omus,
    description: "object manipulation units found in the frames"}}

keyframes:
  type: pandas.ParquetDataset
  filepath: keyframes.parquet
  metadata: {knoxel: {schema: keyframes,
    description: "object positions at each key frame, averaged over the following frames"}}

speed_plot:
  type: pillow.ImageDataset
  filepath: speed_plot.png
  metadata: {knoxel: {format: png,
    description: "speeds, threshold, OMUs and key frames per demonstration (figures 3/4)"}}

knoxels:
  type: pandas.ParquetDataset
  filepath: knoxels.parquet
  metadata: {knoxel: {schema: knoxels,
    description: "one point in the conceptual space per key event"}}

projections:
  type: pandas.ParquetDataset
  filepath: projections.parquet
  metadata: {knoxel: {schema: projections,
    description: "every projection the search considered, with its clusters and time"}}

memberships:
  type: pandas.ParquetDataset
  filepath: memberships.parquet
  metadata: {knoxel: {schema: memberships,
    description: "which knoxels form each cluster of the chosen projections"}}

clusters:
  type: pandas.ParquetDataset
  filepath: clusters.parquet
  metadata: {knoxel: {schema: clusters,
    description: "cluster knoxels and their relation prototype membership"}}

concepts:
  type: pandas.ParquetDataset
  filepath: concepts.parquet
  metadata: {knoxel: {schema: concepts,
    description: "learned, grounded concepts, ready for PDDL, with their wording"}}

concept_plot:
  type: pillow.ImageDataset
  filepath: concept_plot.png
  metadata: {knoxel: {format: png,
    description: "knoxels under the chosen projection, clusters and prototype regions"}}

scene:
  type: pandas.ParquetDataset
  filepath: scene.parquet
  metadata: {knoxel: {schema: scene,
    description: "the reproduction scene as the learning robot perceives it before acting"}}

scene_before:
  type: pillow.ImageDataset
  filepath: scene_before.png
  metadata: {knoxel: {format: png,
    description: "a render of the reproduction scene before execution"}}

domain:
  type: text.TextDataset
  filepath: domain.pddl
  metadata: {knoxel: {format: pddl,
    description: "the PDDL2.1 world model (section 4.2)"}}

problem:
  type: text.TextDataset
  filepath: problem.pddl
  metadata: {knoxel: {format: pddl,
    description: "initial state from perception and the goals in the paper's quantified form"}}

goals:
  type: pandas.ParquetDataset
  filepath: goals.parquet
  metadata: {knoxel: {schema: goals,
    description: "per concept, the formula applied (F3/F4) and its PDDL goal"}}

plan:
  type: pandas.ParquetDataset
  filepath: plan.parquet
  metadata: {knoxel: {schema: plan,
    description: "the validated plan"}}

execution_log:
  type: pandas.ParquetDataset
  filepath: execution_log.parquet
  metadata: {knoxel: {schema: execution_log,
    description: "what the learning robot did and saw, step by step, with replans"}}

final_scene:
  type: pandas.ParquetDataset
  filepath: final_scene.parquet
  metadata: {knoxel: {schema: scene,
    description: "the reproduction scene as the learning robot perceives it after acting"}}

final_truth:
  type: pandas.ParquetDataset
  filepath: final_truth.parquet
  metadata: {knoxel: {schema: scene, evaluation_only: true,
    description: "the simulator's exact final scene"}}

reproduction_states:
  type: pandas.ParquetDataset
  filepath: reproduction_states.parquet
  metadata: {knoxel: {schema: reproduction_states, evaluation_only: true,
    description: "every movable body's pose and joint positions while the learning robot executes, at the camera's frame rate (for knoxel view)"}}

scene_after:
  type: pillow.ImageDataset
  filepath: scene_after.png
  metadata: {knoxel: {format: png,
    description: "a render of the reproduction scene after execution"}}

outcome:
  type: json.JSONDataset
  filepath: outcome.json
  metadata: {knoxel: {format: json,
    description: "whether the learned goal holds, by perception and by the simulator's truth"}}

sweep:
  type: pandas.ParquetDataset
  filepath: sweep.parquet
  metadata: {knoxel: {written_by: [sweep], schema: sweep,
    description: "a regression sweep: one row per scenario and seed, judged by the rule of docs/scenarios.md"}}
