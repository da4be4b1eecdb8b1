# From a raw cloud to sharp features, primitives, a picture and a reconstruction-ready cloud,
# written as PDAL writes pipelines (options beside `type`; a bare file name as the last stage
# is a writer). Run from the repository root:
#   sfcnet pipeline run examples/pipelines/primitives_and_handoff.yaml
# Paths are relative to the working directory; {stem} is the input file's stem.
version: 1
pipeline:
  - type: readers.ply
    tag: raw
    filename: examples/data/part.ply
  - type: filters.sharp_features
    tag: features
    method: learned
  - type: writers.ply
    filename: target/pipeline-out/{stem}_features.ply
  - type: writers.png
    filename: target/pipeline-out/{stem}.png
    view: iso
    width: 640
    height: 480
    primitives: true
  - type: filters.primitives
    inputs: raw
  - type: writers.ply
    filename: target/pipeline-out/{stem}_primitives.ply
  - type: handoff.reconstruction
    tag: handoff
    inputs: [raw]
    points: 3000
    script: target/pipeline-out/{stem}_poisson.mlx
    depth: 8
  - target/pipeline-out/{stem}_handoff.ply
