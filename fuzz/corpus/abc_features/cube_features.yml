curves:
- direction: [1.0, 0.0, 0.0]
  location: [0.0, 0.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [0, 1]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 1.0, 0.0]
  location: [0.0, 0.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [0, 2]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 0.0, 1.0]
  location: [0.0, 0.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [0, 4]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 1.0, 0.0]
  location: [1.0, 0.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [1, 3]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 0.0, 1.0]
  location: [1.0, 0.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [1, 5]
  vert_parameters: [0.0, 1.0]
- direction: [1.0, 0.0, 0.0]
  location: [0.0, 1.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [2, 3]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 0.0, 1.0]
  location: [0.0, 1.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [2, 6]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 0.0, 1.0]
  location: [1.0, 1.0, 0.0]
  sharp: true
  type: Line
  vert_indices: [3, 7]
  vert_parameters: [0.0, 1.0]
- direction: [1.0, 0.0, 0.0]
  location: [0.0, 0.0, 1.0]
  sharp: true
  type: Line
  vert_indices: [4, 5]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 1.0, 0.0]
  location: [0.0, 0.0, 1.0]
  sharp: true
  type: Line
  vert_indices: [4, 6]
  vert_parameters: [0.0, 1.0]
- direction: [0.0, 1.0, 0.0]
  location: [1.0, 0.0, 1.0]
  sharp: true
  type: Line
  vert_indices: [5, 7]
  vert_parameters: [0.0, 1.0]
- direction: [1.0, 0.0, 0.0]
  location: [0.0, 1.0, 1.0]
  sharp: true
  type: Line
  vert_indices: [6, 7]
  vert_parameters: [0.0, 1.0]
surfaces:
- location: [0.0, 0.0, 0.0]
  type: Plane
  vert_indices: [0, 1, 2, 3]
  z_axis: [0.0, 0.0, -1.0]
