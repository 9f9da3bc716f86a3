//! Lane graphs of the built-in town and of CARLA's Town05, and the shipped town against its
//! generator.

use glad::map::{facts, town, Map, Turn};

/// The POIs of the paper's service request.
const PAPER_POIS: [&str; 7] = [
    "start",
    "home",
    "school",
    "gas station 1",
    "gas station 2",
    "grocery store 1",
    "grocery store 2",
];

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
    for name in PAPER_POIS {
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
    // Dead ends a vehicle can drive into (the importer's unlinked junction lanes are unreachable).
    let dead_ends = map
        .graph
        .lanes
        .iter()
        .filter(|l| l.successors.is_empty() && (l.junction.is_none() || !l.predecessors.is_empty()))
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

/// Every successor link closes (the lane's end lies within `MAX_LINK_GAP_M` of the successor's
/// start), on both maps; on Town05 the importer's sideways stub lanes are bypassed (the lane
/// before the stub links to the lane after it) and no junction lane is left half-linked.
#[test]
fn every_link_closes_and_town05_stubs_are_bypassed() {
    use glad::map::geometry::dist;
    use glad::map::graph::MAX_LINK_GAP_M;
    for map in [Map::builtin(), town05()] {
        let lanes = &map.graph.lanes;
        for l in lanes {
            for &s in &l.successors {
                let gap = dist(l.centre.point_at(l.length), lanes[s].centre.point_at(0.0));
                assert!(
                    gap <= MAX_LINK_GAP_M,
                    "{} → {}: {gap} m",
                    l.name(),
                    lanes[s].name()
                );
                assert!(lanes[s].predecessors.contains(&l.id));
            }
            if l.junction.is_some() {
                assert_eq!(
                    l.successors.is_empty(),
                    l.predecessors.is_empty(),
                    "{} is linked on one side only",
                    l.name()
                );
            }
        }
    }
    let map = town05();
    let g = &map.graph;
    // Road 84, section 3, lane 1 was linked to lane 2 of section 2 (3.5 m long, at a right angle
    // to it, starting a lane width away); it now links to where it ends, and that lane is
    // unreachable.
    let (before, stub) = (
        g.find("84", 1, Some(3)).unwrap(),
        g.find("84", 2, Some(2)).unwrap(),
    );
    assert!(g.lanes[stub].predecessors.is_empty() && g.lanes[stub].successors.is_empty());
    let after = g.lanes[before].successors.clone();
    assert_eq!(after.len(), 1, "{after:?}");
    assert_ne!(after[0], stub);
    // Most of Town05's junction lanes still connect.
    let linked = g
        .lanes
        .iter()
        .filter(|l| l.junction.is_some() && !l.successors.is_empty())
        .count();
    assert!(linked > 1200, "{linked} linked junction lanes");
}

/// Town05's elevated highway carries its height: its lanes rise several metres above the streets
/// they cross, and a car on the bridge and a car on the street under it never touch.
#[test]
fn a_bridge_and_the_street_under_it_never_touch() {
    use glad::world::{Driver, SpawnSpec, World, WorldConfig};
    let map = town05();
    let lanes = &map.graph.lanes;
    // A point of a lane 4 m or more above a street lane it crosses (the highway over the town).
    let (high, s_high, low, s_low) = lanes
        .iter()
        .filter(|l| l.junction.is_none() && l.elevation.range().1 > 4.0)
        .find_map(|h| {
            (0..(h.length as usize)).step_by(2).find_map(|k| {
                let (p, z) = (h.centre.point_at(k as f32), h.elevation.at(k as f32));
                lanes.iter().filter(|g| g.junction.is_none()).find_map(|g| {
                    let st = g.centre.project(p);
                    (st.beyond == 0.0 && st.t.abs() < 0.5 && z - g.elevation.at(st.s) > 4.0)
                        .then_some((h.id, k as f32, g.id, st.s))
                })
            })
        })
        .expect("Town05 has a bridge over a street");
    assert!(lanes[high].elevation.at(s_high) - lanes[low].elevation.at(s_low) > 4.0);
    let mut world = World::new(&map, WorldConfig::default());
    let spec = |lane, s| SpawnSpec {
        driver: Driver::Scripted,
        ..SpawnSpec::idm_car(lane, s, 0.0, 0.0, false, 1)
    };
    let (a, b) = (
        world.spawn(spec(high, s_high)),
        world.spawn(spec(low, s_low)),
    );
    assert!(world.levels_apart(a, b));
    assert_eq!(world.body_gap(a, b), f32::INFINITY);
    for _ in 0..5 {
        assert!(world.step_tick().is_empty(), "a contact across levels");
    }
    // Neither counts the other as being on its lane.
    assert!(world.leader_of(b).is_none_or(|l| l.distance > 10.0));
}

/// Town05's POI file (`maps/Town05.pois.toml`) puts the paper's request on the lanes of the
/// authors' abstract graph: every POI resolves on its lane, and GLAD plans the whole request.
#[test]
fn the_paper_request_plans_on_town05() {
    use glad::planner::{Method, Planner, SafetyTable, ServiceRequest};
    let map = town05();
    for name in PAPER_POIS {
        assert!(map.poi(name).is_some(), "Town05 has no POI `{name}`");
    }
    // The lanes the authors' graph names (road:lane): start 37 = 14:-2, school 17 = 5:-2.
    let at = |name: &str| {
        let l = &map.graph.lanes[map.pois.iter().find(|p| p.name == name).unwrap().lane];
        (l.road.clone(), l.od_lane)
    };
    assert_eq!(at("start"), ("14".to_string(), -2));
    assert_eq!(at("school"), ("5".to_string(), -2));
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    // clingo, and the exact search: the same plan.
    let plan = Planner::new(&map)
        .plan(&req, Method::Glad, &SafetyTable::new())
        .unwrap();
    let searched = Planner::new(&map)
        .with_leg_solver(glad::planner::LegSolver::Search)
        .plan(&req, Method::Glad, &SafetyTable::new())
        .unwrap();
    assert_eq!(plan.objective, searched.objective);
    assert_eq!(plan.violations, 0);
    assert_eq!(plan.legs.len(), 4);
    // About the length of the authors' risk-free route on their graph (1,334 m).
    assert!(
        (1000.0..2000.0).contains(&plan.cost.distance),
        "{} m",
        plan.cost.distance
    );
}

/// Every lane outside a junction that leads on has a link fact, however many lane sections the
/// junction's connecting road has (Town05's have up to ten); merges are planned only where a
/// lane change fits.
#[test]
fn every_lane_that_leads_on_is_linked_and_merges_fit() {
    use glad::map::graph::MIN_MERGE_LANE_M;
    for map in [Map::builtin(), town05()] {
        let g = &map.graph;
        let linked: std::collections::BTreeSet<glad::map::LaneIdx> = facts::links(g)
            .into_iter()
            .map(|(from, _, _)| from)
            .collect();
        let pairs: std::collections::BTreeSet<(glad::map::LaneIdx, glad::map::LaneIdx)> =
            g.merge_pairs().collect();
        let unlinked: Vec<String> = g
            .lanes
            .iter()
            .filter(|l| l.junction.is_none() && !l.successors.is_empty())
            .filter(|l| !linked.contains(&l.id))
            .map(|l| l.name())
            .collect();
        assert!(
            unlinked.is_empty(),
            "{}: no link from {unlinked:?}",
            map.name
        );
        let mut short_neighbours = 0;
        for l in g.lanes.iter().filter(|l| l.junction.is_none()) {
            if let Some(left) = l.left {
                let fits = pairs.contains(&(l.id, left));
                let long = l.length >= MIN_MERGE_LANE_M && g.lanes[left].length >= MIN_MERGE_LANE_M;
                assert_eq!(fits, long, "{} ↔ {}", l.name(), g.lanes[left].name());
                short_neighbours += usize::from(!long);
            }
        }
        let text = facts::asp_facts(g);
        assert_eq!(
            text.lines().filter(|l| l.starts_with("leftof(")).count(),
            pairs.len()
        );
        if map.name == "Town05" {
            assert!(short_neighbours > 0, "Town05 has short lane sections");
        }
    }
}

/// MINI minimises plan length: where a flagged merge leaves it a choice of detours on Town05, it
/// takes the one of fewest behaviors, GLAD the one of fewest metres (and turns) — and somewhere on the map the
/// two differ, so MINI is not GLAD under another name.
#[test]
fn mini_detours_by_behaviors_and_glad_by_metres_on_town05() {
    use glad::planner::{LegSolver, Method, Planner, SafetyTable, ServiceRequest};
    let map = town05();
    let planner = Planner::with_risk_price(&map, 150).with_leg_solver(LegSolver::Search);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let (mut checked, mut differ) = (0, 0);
    for (lane, left) in map.graph.merge_pairs() {
        for (from, to) in [(lane, left), (left, lane)] {
            let flagged = SafetyTable::from([((from, to), 0.0)]);
            let leg = |m: Method| {
                planner.leg_under(from, req.destination, &flagged, m.objective_with(150))
            };
            let (Ok(mini), Ok(glad)) = (leg(Method::Mini), leg(Method::Glad)) else {
                continue;
            };
            let none = SafetyTable::new();
            let (cm, cg) = (
                planner.solver().cost(&mini, &none),
                planner.solver().cost(&glad, &none),
            );
            assert!(
                cm.behaviors <= cg.behaviors,
                "{from:?}→{to:?}: {cm:?} vs {cg:?}"
            );
            // GLAD's metres count 25 a turn.
            let by_glad = |c: &glad::planner::PlanCost| {
                glad::planner::objective_value(Method::Glad.objective_with(150), c)
            };
            assert!(
                by_glad(&cg) <= by_glad(&cm) + 1e-6,
                "{from:?}→{to:?}: {cm:?} vs {cg:?}"
            );
            checked += 1;
            differ += usize::from(cm.behaviors < cg.behaviors && by_glad(&cg) < by_glad(&cm));
        }
    }
    assert!(
        checked > 20 && differ > 0,
        "{checked} flagged merges, {differ} where MINI ≠ GLAD"
    );
}
