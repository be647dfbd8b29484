#!/usr/bin/env bash
# Writes the seed corpora under fuzz/corpus/<target>/ from the repository's own files and
# from what the project's own commands write (`rung simulate`, `rung plan`), then the binary
# seeds with seedgen (PNGs, CDR messages, MCAP bags). Run from the repository root:
#   fuzz/seed.sh            (RUNG="path/to/rung" to use a built binary)
# The corpora are then grown by `make fuzz` and minimised with `cargo fuzz cmin`.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNG=${RUNG:-"cargo run --release -q -p rung-cli --"}
C=fuzz/corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p $C/dataset $C/png $C/urdf $C/config_toml $C/plan_files $C/cdr $C/bag

# A selector byte, then a file's bytes.
seed() { { printf "\\x$(printf %02x "$2")"; cat "$3"; } > "$C/$1/$4"; }

$RUNG simulate --preset ladder --count 2 --seed 9 -o "$tmp/ladders" > /dev/null
$RUNG simulate --preset paper-evaluation --seed 7 -o "$tmp/paper" > /dev/null
$RUNG plan --rung 1.0,0.1,0.6 --diameter-mm 32 -o "$tmp/plan" > /dev/null

# dataset: even = camera.yaml, odd = frames.csv beside the target's fixed 8x6 camera and PNGs.
seed dataset 0 "$tmp/ladders/camera.yaml" camera_sim.yaml
cat > "$tmp/ros.yaml" <<'YAML'
image_width: 640
image_height: 480
camera_name: xtion_rgb
camera_matrix:
  rows: 3
  cols: 3
  data: [570.3422, 0, 319.5, 0, 570.3422, 239.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.01, -0.02, 0, 0, 0.003]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [570.3422, 0, 319.5, 0, 0, 570.3422, 239.5, 0, 0, 0, 1, 0]
YAML
seed dataset 2 "$tmp/ros.yaml" camera_ros.yaml
# The simulated datasets' columns, their pixels moved into the fixed 8x6 image and their
# images renamed to the fixed ones.
fix() { sed -E '1!s/^[^,]*,[^,]*,[^,]*,[^,]*,/f0.png,f0_depth.png,3.5,2.5,/' "$1"; }
head -3 "$tmp/ladders/frames.csv" | fix /dev/stdin > "$tmp/ladders.csv"
head -6 "$tmp/paper/frames.csv" | fix /dev/stdin > "$tmp/paper.csv"
seed dataset 1 "$tmp/ladders.csv" frames_ladders.csv
seed dataset 1 "$tmp/paper.csv" frames_paper.csv
printf 'color,depth,u,v,diameter_mm,sequence,note\nf0.png,f0_depth.png,3.25,2.5,22,a,"kept, ""quoted"""\nbig.png,f0_depth.png,1,1,,b,x\n' > "$tmp/mixed.csv"
seed dataset 3 "$tmp/mixed.csv" frames_mixed.csv

# urdf: the robot, and a two-link arm with every joint kind and shape.
cp urdf/rung_robot.urdf $C/urdf/rung_robot.urdf
cat > $C/urdf/two_links.urdf <<'XML'
<robot name="r">
  <link name="a"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <link name="b"><collision><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision></link>
  <link name="c"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="d"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2" rpy="0 0 1.57"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="0.1" effort="1"/></joint>
  <joint name="j3" type="continuous"><parent link="c"/><child link="d"/><axis xyz="0 1 0"/></joint>
</robot>
XML

# config_toml: the first byte chooses the reader (see fuzz_targets/config_toml.rs).
for pair in 0:estimator 1:detection 2:planner 3:robot 4:hook 5:trials 6:sensor 7:node; do
  seed config_toml "${pair%%:*}" "config/${pair#*:}.toml" "${pair#*:}.toml"
done
cat > "$tmp/calibration.toml" <<'TOML'
sphere_diameter_m = 0.16
focal_px2 = 325242.0
inclination_corrected = true
slope_m_per_point = [0.0001, -0.00002, 0.000003]
intercept_m = [0.001, 0.002, -0.0005]
distance_range_m = [0.6, 1.2]

[[lines]]
distance_m = 0.9
slope_m_per_point = 0.0001
intercept_m = 0.001
r2 = 0.99
rms_mm = 0.8
frames = 50
cells = [[0.018, 120.0, 1.0], [0.032, 210.0, 1.2]]
TOML
seed config_toml 8 "$tmp/calibration.toml" calibration.toml
cat > "$tmp/scene.toml" <<'TOML'
[[obstacle]]
name = "wall"
shape = "box"
size_m = [0.1, 2.0, 2.0]
xyz_m = [1.5, 0, 1]
rpy_rad = [0, 0, 0]

[[obstacle]]
name = "rail"
shape = "cylinder"
radius_m = 0.02
length_m = 1.8
xyz_m = [1.0, 0.3, 0.9]
rpy_rad = [0, 0.1, 0]

[[obstacle]]
name = "pole"
shape = "capsule"
radius_m = 0.03
length_m = 1.0
xyz_m = [0.8, -0.5, 0.5]
rpy_rad = [0, 0, 0]

[[obstacle]]
name = "ball"
shape = "sphere"
radius_m = 0.1
xyz_m = [1, 0, 0.5]
rpy_rad = [0, 0, 0]
TOML
seed config_toml 9 "$tmp/scene.toml" scene.toml

# plan_files: even = plan.json (compacted), odd = trajectory.csv.
python3 -c 'import json,sys; print(json.dumps(json.load(open(sys.argv[1])), separators=(",", ":")))' \
  "$tmp/plan/plan.json" > "$tmp/plan.json"
seed plan_files 0 "$tmp/plan.json" plan.json
head -12 "$tmp/plan/trajectory.csv" > "$tmp/trajectory.csv"
seed plan_files 1 "$tmp/trajectory.csv" trajectory.csv

# cdr: the reference encodings in tests/data/cdr, each behind its type's selector.
for pair in 0:sensor_msgs__msg__Image 2:sensor_msgs__msg__CameraInfo 3:geometry_msgs__msg__PointStamped \
  4:nav_msgs__msg__Odometry 5:sensor_msgs__msg__JointState 6:trajectory_msgs__msg__JointTrajectory \
  9:geometry_msgs__msg__Twist 9:geometry_msgs__msg__PoseStamped 10:std_msgs__msg__Header \
  11:visualization_msgs__msg__Marker; do
  seed cdr "${pair%%:*}" "tests/data/cdr/${pair#*:}.cdr" "ref_${pair#*:}.bin"
done

# png, cdr, bag: written by the project's own writers.
(cd fuzz && cargo run --release -q --manifest-path seedgen/Cargo.toml --target-dir ../target/fuzz-seedgen)
du -sh $C/*
