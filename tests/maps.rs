//! Lane graphs of the built-in town and of CARLA's Town05, and the shipped town against its
//! generator.

use glad::map::{facts, town, Map, Turn};

/// CARLA's Town05, shipped in `maps/` (see `maps/README.md`).
fn town05() -> Map {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr");
    Map::load(path).unwrap_or_else(|e| panic!("{path} must load: {e}"))
}

/// Left/right links are mutual, stay in the lane section, and never join opposite directions.
fn check_adjacency(map: &Map) {
    for lane in &map.graph.lanes {
        if let Some(l) = lane.left {
            assert_eq!(
                map.graph.lanes[l].right,
                Some(lane.id),
                "{} ↔ {}",
                lane.name(),
                map.graph.lanes[l].name()
            );
            assert_eq!(map.graph.lanes[l].road, lane.road);
            assert_eq!(map.graph.lanes[l].section, lane.section);
            assert_eq!(map.graph.lanes[l].od_lane.signum(), lane.od_lane.signum());
        }
    }
}

#[test]
fn shipped_town_is_what_the_generator_writes() {
    let spec = town::TownSpec::default();
    assert_eq!(
        glad::map::BUILTIN_TOWN_XODR,
        town::generate(&spec),
        "run `glad make-town` to refresh maps/"
    );
    assert_eq!(glad::map::BUILTIN_TOWN_POIS, town::pois_toml());
}

#[test]
fn glad_town_lane_graph() {
    let map = Map::builtin();
    let s = map.summary();
    assert_eq!(s.junctions, 12);
    assert!(s.merge_roads >= 24, "{} merge roads", s.merge_roads);
    // Lanes per direction are 2 or 3, every lane 3.5 m wide and drivable onwards.
    for r in &map.merge_roads {
        assert!((2..=3).contains(&r.lanes.len()), "{}", r.name);
        assert!(r.length >= 40.0);
    }
    for lane in &map.graph.lanes {
        assert!(!lane.successors.is_empty(), "dead end at {}", lane.name());
        assert!((lane.width - 3.5).abs() < 1e-3);
        assert_eq!(lane.turn.is_some(), lane.junction.is_some());
    }
    check_adjacency(&map);
    // Road 1 runs east: its right lanes drive east, -1 left of -2.
    let a = map.graph.find("1", -1, None).unwrap();
    let b = map.graph.find("1", -2, None).unwrap();
    assert_eq!(map.graph.lanes[b].left, Some(a));
    assert!(map.graph.lanes[a].centre.heading_at(10.0).abs() < 1e-3);
    // Junction lanes of every kind, and the facts the planner needs.
    for turn in [Turn::Straight, Turn::Left, Turn::Right] {
        assert!(
            map.graph.lanes.iter().any(|l| l.turn == Some(turn)),
            "no {turn:?} lane"
        );
    }
    let text = facts::asp_facts(&map.graph);
    for pred in ["lane(", "leftof(", "lturn(", "rturn(", "passsignal("] {
        assert!(text.lines().any(|l| l.starts_with(pred)), "no {pred} facts");
    }
    // From the inner eastbound lane of road 1 a left turn and a straight crossing exist.
    let links: Vec<_> = facts::links(&map.graph)
        .into_iter()
        .filter(|(from, _, _)| *from == a)
        .collect();
    assert!(links.iter().any(|l| l.2 == facts::Link::LeftTurn));
    assert!(links.iter().any(|l| l.2 == facts::Link::PassSignal));
    // POIs: all seven of the paper's service request.
    for name in [
        "start",
        "home",
        "school",
        "gas station 1",
        "gas station 2",
        "grocery store 1",
        "grocery store 2",
    ] {
        assert!(map.poi(name).is_some(), "missing POI {name}");
    }
}

#[test]
fn town05_loads_with_enough_merge_roads() {
    let map = town05();
    let s = map.summary();
    assert!(s.merge_roads >= 24, "{} merge roads", s.merge_roads);
    assert!(s.lanes > 1000 && s.junctions > 10, "{s:?}");
    check_adjacency(&map);
    let dead_ends = map
        .graph
        .lanes
        .iter()
        .filter(|l| l.successors.is_empty())
        .count();
    assert!(
        dead_ends * 100 < map.graph.lanes.len(),
        "{dead_ends} dead ends"
    );
    let text = facts::asp_facts(&map.graph);
    for pred in ["lturn(", "rturn(", "passsignal("] {
        assert!(text.lines().any(|l| l.starts_with(pred)), "no {pred} facts");
    }
}
