//! The renderer on Mesa's lavapipe (or a GPU): cameras look where they should, classes match what is
//! in view, and rendering is deterministic.

use glad::map::Map;
use glad::render::scene::class;
use glad::render::{CameraConfig, Renderer};
use glad::trial::{Affordance, Frame, VehiclePose};
use glad::world::CAR_MODELS;

const SIZE: usize = 64;

fn pose(id: usize, x: f32, y: f32, yaw: f32, colour: [u8; 3]) -> VehiclePose {
    VehiclePose {
        id: glad::world::VehicleId::new(id),
        model: CAR_MODELS[2],
        colour,
        x,
        y,
        yaw,
        speed: 5.0,
    }
}

/// The ego on road 1 (eastbound inner lane 1:-1) with one red car 10 m ahead in the same lane.
fn scene(map: &Map) -> Vec<Frame> {
    let lane = &map.graph.lanes[map.graph.find("1", -1, None).unwrap()];
    let p = lane.centre.point_at(30.0);
    let q = lane.centre.point_at(40.0);
    let frame = |offset| Frame {
        offset,
        vehicles: vec![
            pose(0, p[0], p[1], 0.0, [30, 80, 220]),
            pose(1, q[0], q[1], 0.0, [220, 20, 20]),
        ],
        affordance: Affordance([0.0; 10]),
    };
    vec![frame(-10), frame(-2), frame(-1), frame(0)]
}

/// Class and colour at (row, col) of view (frame, cam).
fn at(
    img: &glad::render::RenderedInstance,
    frame: usize,
    cam: usize,
    row: usize,
    col: usize,
) -> (u8, [u8; 3]) {
    let view = frame * 4 + cam;
    let k = (view * SIZE + row) * SIZE + col;
    (
        img.classes[k],
        [img.rgb[k * 3], img.rgb[k * 3 + 1], img.rgb[k * 3 + 2]],
    )
}

fn count(img: &glad::render::RenderedInstance, frame: usize, cam: usize, cls: u8) -> usize {
    let view = frame * 4 + cam;
    img.classes[view * SIZE * SIZE..(view + 1) * SIZE * SIZE]
        .iter()
        .filter(|&&c| c == cls)
        .count()
}

#[test]
fn cameras_see_the_road_the_sky_and_the_car_ahead() {
    let map = Map::builtin();
    let r = Renderer::new(
        &map,
        CameraConfig {
            image_size: SIZE as u32,
            ..CameraConfig::default()
        },
    )
    .expect("an adapter (mesa-vulkan-drivers)");
    let frames = scene(&map);
    let out = r.render(&[&frames, &frames]).unwrap();
    assert_eq!(out.len(), 2);
    let img = &out[0];
    assert_eq!(img.rgb.len(), 16 * SIZE * SIZE * 3);
    for cam in 0..4 {
        assert_eq!(
            at(img, 0, cam, 0, SIZE / 2).0,
            class::SKY,
            "camera {cam}: sky at the top"
        );
        assert_eq!(
            at(img, 0, cam, SIZE - 1, SIZE / 2).0,
            class::ROAD,
            "camera {cam}: road below"
        );
    }
    // The red car 10 m ahead: in the front camera, red-ish vehicle pixels near the centre; none behind.
    let front = count(img, 0, 0, class::VEHICLE);
    assert!(front > 20, "front camera sees {front} vehicle pixels");
    // Its paint is red: many vehicle pixels of the front view are red (glass and tyres are dark).
    let red = (0..SIZE * SIZE)
        .map(|k| at(img, 0, 0, k / SIZE, k % SIZE))
        .filter(|(c, rgb)| *c == class::VEHICLE && rgb[0] as i32 > rgb[2] as i32 + 40)
        .count();
    assert!(red * 4 > front, "{red} of {front} vehicle pixels are red");
    assert_eq!(
        count(img, 0, 1, class::VEHICLE),
        0,
        "nothing behind the ego"
    );
    // Lane markings and sidewalks are in view somewhere.
    assert!(
        (0..4)
            .map(|c| count(img, 0, c, class::LANE_MARKING))
            .sum::<usize>()
            > 0
    );
    assert!(
        (0..4)
            .map(|c| count(img, 0, c, class::SIDEWALK))
            .sum::<usize>()
            > 0
    );
    // Same scene, same pixels: within a batch and across submissions.
    assert_eq!(out[0], out[1]);
    assert_eq!(r.render(&[&frames]).unwrap()[0], out[0]);
}

#[test]
fn bad_batches_are_refused() {
    let map = Map::builtin();
    let r = Renderer::new(
        &map,
        CameraConfig {
            image_size: 16,
            ..CameraConfig::default()
        },
    )
    .unwrap();
    let frames = scene(&map);
    assert!(r.render(&[]).is_err());
    assert!(r.render(&[&frames[..3]]).is_err());
    assert!(Renderer::new(
        &map,
        CameraConfig {
            image_size: 0,
            ..CameraConfig::default()
        }
    )
    .is_err());
}

/// Frustum culling leaves every pixel as drawing the whole static scene gives, on glad-town and
/// on Town05, for egos on lanes all over each map with a car ahead and one behind; and each view
/// draws well under the whole scene.
#[test]
fn culling_leaves_every_pixel_as_it_was() {
    let town05 = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../maps/Town05.xodr")).unwrap();
    for map in [Map::builtin(), town05] {
        let mut r = Renderer::new(
            &map,
            CameraConfig {
                image_size: SIZE as u32,
                ..CameraConfig::default()
            },
        )
        .unwrap();
        let lanes = &map.graph.lanes;
        let picked: Vec<usize> = (0..lanes.len())
            .step_by((lanes.len() / 12).max(1))
            .collect();
        let instances: Vec<Vec<Frame>> = picked
            .iter()
            .map(|&l| {
                let c = &lanes[l].centre;
                let s = c.length() / 2.0;
                let at = |ds: f32| {
                    let p = c.point_at(s + ds);
                    (p, c.heading_at(s + ds))
                };
                let ((p, h), (q, hq), (b, hb)) = (at(0.0), at(9.0), at(-8.0));
                let frame = |offset| Frame {
                    offset,
                    vehicles: vec![
                        pose(0, p[0], p[1], h, [30, 80, 220]),
                        pose(1, q[0], q[1], hq, [220, 20, 20]),
                        pose(2, b[0], b[1], hb, [20, 200, 20]),
                    ],
                    affordance: Affordance([0.0; 10]),
                };
                vec![frame(-10), frame(-2), frame(-1), frame(0)]
            })
            .collect();
        let batch: Vec<&[Frame]> = instances.iter().map(|f| f.as_slice()).collect();
        let culled = r.render(&batch).unwrap();
        r.set_frustum_culling(false);
        let whole = r.render(&batch).unwrap();
        for (k, (a, b)) in culled.iter().zip(&whole).enumerate() {
            assert!(
                a == b,
                "{}: instance {k} (lane {}) differs when culled",
                map.name,
                picked[k]
            );
        }
        let (mut drawn, mut total) = (0u64, 0u64);
        for frames in &instances {
            let ego = &frames[0].vehicles[0];
            for cam in 0..4 {
                let (d, t) = r.static_triangles_in_view(ego.x, ego.y, ego.yaw, cam);
                drawn += d as u64;
                total += t as u64;
            }
        }
        assert!(
            drawn * 2 < total,
            "{}: views draw {drawn} of {total} static triangles",
            map.name
        );
    }
}

/// A layout of five cameras (the paper's four and one on the front-left corner looking ahead-left) renders
/// through the renderer and round-trips through the dataset writer and reader: the first four
/// cameras' pixels are the paper layout's, the fifth sees sky and road, and the file's `/im` has
/// five cameras along its camera axis.
#[test]
fn a_five_camera_layout_renders_and_round_trips_through_a_dataset() {
    use glad::dataset::{compress_chunk, write_dataset, DatasetFile, DatasetMeta, InstanceRecord};
    use glad::trial::layout::{Camera, InstanceLayout, Mount, PAPER_CAMERAS};

    let map = Map::builtin();
    let config = CameraConfig {
        image_size: SIZE as u32,
        ..CameraConfig::default()
    };
    // A fifth camera on the front-left corner, looking half-way between ahead and left.
    let corner = Camera {
        name: "front-left",
        mount: Mount {
            ahead: 1.0,
            left_m: 0.95,
            look_rad: std::f32::consts::FRAC_PI_4,
        },
    };
    let mut cameras = PAPER_CAMERAS.to_vec();
    cameras.push(corner);
    let offsets = InstanceLayout::paper().frame_offsets().to_vec();
    let layout = InstanceLayout::new(cameras, offsets.clone()).unwrap();
    let five = Renderer::with_layout(&map, config, layout.clone()).unwrap();
    let four = Renderer::new(&map, config).unwrap();
    let frames = scene(&map);
    let wide = five.render(&[&frames]).unwrap().remove(0);
    let paper = four.render(&[&frames]).unwrap().remove(0);
    let plane = SIZE * SIZE;
    assert_eq!(wide.rgb.len(), 4 * 5 * plane * 3);
    assert_eq!(wide.classes.len(), 4 * 5 * plane);
    for frame in 0..4 {
        for cam in 0..4 {
            let (w, p) = (layout.view(frame, cam), frame * 4 + cam);
            assert!(
                wide.classes[w * plane..(w + 1) * plane]
                    == paper.classes[p * plane..(p + 1) * plane]
                    && wide.rgb[w * plane * 3..(w + 1) * plane * 3]
                        == paper.rgb[p * plane * 3..(p + 1) * plane * 3],
                "frame {frame}, camera {cam} differs from the paper layout's"
            );
        }
        let corner_view = &wide.classes[layout.view(frame, 4) * plane..][..plane];
        assert_eq!(
            corner_view[SIZE / 2],
            class::SKY,
            "the corner camera: sky at the top"
        );
        assert!(
            [class::ROAD, class::LANE_MARKING].contains(&corner_view[plane - SIZE / 2]),
            "the corner camera: road below, not {}",
            corner_view[plane - SIZE / 2]
        );
        for cam in 0..4 {
            assert!(
                corner_view != &wide.classes[layout.view(frame, cam) * plane..][..plane],
                "the corner camera sees what camera {cam} sees"
            );
        }
    }
    // A frame count other than the layout's is refused.
    assert!(five.render(&[&frames[..3]]).is_err());

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("five.h5");
    let meta = DatasetMeta {
        image_size: SIZE as u32,
        frame_offsets: offsets,
        cameras: layout.camera_names(),
        label_rule: "paper".into(),
        map_name: map.name.clone(),
        map_sha256: map.sha256.clone(),
        config: String::new(),
        generator: "test".into(),
        run_seed: 1,
        run_count: 1,
        roads: map.merge_roads.iter().map(|r| r.name.clone()).collect(),
        segmentation: true,
        affordance_names: glad::trial::AFFORDANCE_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect(),
        source: Default::default(),
    };
    let record = InstanceRecord {
        index: 0,
        label: 1,
        behavior: 0,
        road: 0,
        seed: 7,
        min_gap: 0.5,
        collision: 0,
        affordance: vec![0.25; 4 * glad::trial::AFFORDANCE_LEN],
        im_chunk: compress_chunk(&wide.rgb),
        seg_chunk: Some(compress_chunk(&wide.classes)),
        weight: 1.0,
    };
    write_dataset(&path, &meta, &[record]).unwrap();
    let file = DatasetFile::open(&path).unwrap();
    assert_eq!(
        file.meta().cameras,
        ["front", "back", "left", "right", "front-left"]
    );
    assert_eq!(file.meta().im_shape(1), [1, 4, 5, SIZE, SIZE, 3]);
    assert_eq!(file.read_im(0).unwrap(), wide.rgb);
    assert_eq!(file.read_segmentation(0).unwrap(), wide.classes);
}
