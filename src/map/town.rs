//! The generator of the built-in town, `maps/glad-town.xodr`: a grid of signal-free junctions joined by
//! straight two- and three-lane roads, with sidewalks, lane markings and turning lanes through every
//! junction, written as OpenDRIVE 1.6 text. `glad make-town` writes it; a test checks that the shipped
//! file is exactly what this generator produces.
//!
//! Layout: junction nodes on a `cols × rows` grid, `spacing` metres apart. Road `(i,j)→(i+1,j)` runs east
//! and has id `1 + j·(cols−1) + i`; road `(i,j)→(i,j+1)` runs north and has id `H + 1 + i·(rows−1) + j`
//! where `H` is the number of east–west roads. Junction `(i,j)` has id `100 + j·cols + i`; connecting
//! roads are numbered from 1000. Right-hand traffic: negative lane ids drive along the reference line.

use std::fmt::Write;

/// Parameters of the generated town.
#[derive(Debug, Clone)]
pub struct TownSpec {
    /// Junction columns.
    pub cols: usize,
    /// Junction rows.
    pub rows: usize,
    /// Distance (m) between neighbouring junction centres.
    pub spacing: f64,
    /// Distance (m) from a junction centre to where its roads begin.
    pub junction_radius: f64,
    /// Driving-lane width (m).
    pub lane_width: f64,
    /// Sidewalk width (m).
    pub sidewalk_width: f64,
}

impl Default for TownSpec {
    fn default() -> Self {
        Self {
            cols: 4,
            rows: 3,
            spacing: 120.0,
            junction_radius: 16.0,
            lane_width: 3.5,
            sidewalk_width: 2.5,
        }
    }
}

impl TownSpec {
    /// Lanes per direction of the east–west roads in row `j`: three on the middle row, else two.
    fn lanes_east_west(&self, j: usize) -> usize {
        if j == self.rows / 2 {
            3
        } else {
            2
        }
    }

    /// Lanes per direction of the north–south roads in column `i`: three in the third column, else two.
    fn lanes_north_south(&self, i: usize) -> usize {
        if i == 2 {
            3
        } else {
            2
        }
    }

    fn node(&self, i: usize, j: usize) -> [f64; 2] {
        [i as f64 * self.spacing, j as f64 * self.spacing]
    }

    fn junction_id(&self, i: usize, j: usize) -> usize {
        100 + j * self.cols + i
    }
}

struct RoadDef {
    id: usize,
    from: (usize, usize),
    to: (usize, usize),
    lanes: usize,
    start: [f64; 2],
    heading: f64,
    length: f64,
}

/// One road end at a junction.
struct Arm {
    road: usize,
    /// Unit vector from the junction centre along the road.
    dir: [f64; 2],
    lanes: usize,
    /// The road's reference line starts at this junction.
    starts_here: bool,
}

impl Arm {
    /// OpenDRIVE id of the k-th (1-based, from the centre line) lane driving into the junction.
    fn incoming_id(&self, k: usize) -> i32 {
        if self.starts_here {
            k as i32
        } else {
            -(k as i32)
        }
    }
    /// OpenDRIVE id of the k-th lane driving out of the junction.
    fn outgoing_id(&self, k: usize) -> i32 {
        -self.incoming_id(k)
    }
    fn contact(&self) -> &'static str {
        if self.starts_here {
            "start"
        } else {
            "end"
        }
    }
}

fn right_of(u: [f64; 2]) -> [f64; 2] {
    [u[1], -u[0]]
}
fn left_of(u: [f64; 2]) -> [f64; 2] {
    [-u[1], u[0]]
}
fn add(a: [f64; 2], b: [f64; 2], k: f64) -> [f64; 2] {
    [a[0] + b[0] * k, a[1] + b[1] * k]
}

fn roads_of(spec: &TownSpec) -> Vec<RoadDef> {
    let mut roads = Vec::new();
    let r = spec.junction_radius;
    let len = spec.spacing - 2.0 * r;
    for j in 0..spec.rows {
        for i in 0..spec.cols - 1 {
            let n = spec.node(i, j);
            roads.push(RoadDef {
                id: 1 + j * (spec.cols - 1) + i,
                from: (i, j),
                to: (i + 1, j),
                lanes: spec.lanes_east_west(j),
                start: [n[0] + r, n[1]],
                heading: 0.0,
                length: len,
            });
        }
    }
    let h = spec.rows * (spec.cols - 1);
    for i in 0..spec.cols {
        for j in 0..spec.rows - 1 {
            let n = spec.node(i, j);
            roads.push(RoadDef {
                id: h + 1 + i * (spec.rows - 1) + j,
                from: (i, j),
                to: (i, j + 1),
                lanes: spec.lanes_north_south(i),
                start: [n[0], n[1] + r],
                heading: std::f64::consts::FRAC_PI_2,
                length: len,
            });
        }
    }
    roads
}

fn lane_xml(out: &mut String, id: i32, kind: &str, width: f64, mark: &str, color: &str) {
    let _ = write!(
        out,
        "        <lane id=\"{id}\" type=\"{kind}\" level=\"false\">\n          <link/>\n"
    );
    let _ = writeln!(
        out,
        "          <width sOffset=\"0.0\" a=\"{width:.3}\" b=\"0.0\" c=\"0.0\" d=\"0.0\"/>"
    );
    let _ = writeln!(out, "          <roadMark sOffset=\"0.0\" type=\"{mark}\" weight=\"standard\" color=\"{color}\" width=\"0.15\" laneChange=\"both\"/>");
    if kind == "sidewalk" {
        let _ = writeln!(
            out,
            "          <height sOffset=\"0.0\" inner=\"0.15\" outer=\"0.15\"/>"
        );
    }
    out.push_str("        </lane>\n");
}

/// A cubic Hermite curve from the origin heading +u to `end` with heading `dtheta`, as the
/// coefficients of an OpenDRIVE `paramPoly3` over a normalized parameter, and its arc length (m).
fn hermite(end: [f64; 2], dtheta: f64) -> ([f64; 4], [f64; 4], f64) {
    let chord = (end[0] * end[0] + end[1] * end[1]).sqrt();
    let m = chord * if dtheta.abs() > 0.3 { 1.17 } else { 1.0 };
    let (m0, m1) = ([m, 0.0], [m * dtheta.cos(), m * dtheta.sin()]);
    let coef = |k: usize| {
        [
            0.0,
            m0[k],
            3.0 * end[k] - 2.0 * m0[k] - m1[k],
            -2.0 * end[k] + m0[k] + m1[k],
        ]
    };
    let (u, v) = (coef(0), coef(1));
    // Arc length by Simpson's rule on |P'(p)|.
    let speed = |p: f64| {
        let du = u[1] + 2.0 * u[2] * p + 3.0 * u[3] * p * p;
        let dv = v[1] + 2.0 * v[2] * p + 3.0 * v[3] * p * p;
        (du * du + dv * dv).sqrt()
    };
    let n = 400;
    let h = 1.0 / n as f64;
    let mut acc = speed(0.0) + speed(1.0);
    for k in 1..n {
        acc += speed(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    (u, v, acc * h / 3.0)
}

/// Writes the town as OpenDRIVE text: the header, every road, then every junction's connecting
/// roads followed by the junction records. The output is a pure function of `spec`.
pub fn generate(spec: &TownSpec) -> String {
    let roads = roads_of(spec);
    let mut x = String::new();
    header_xml(&mut x, spec);
    for rd in &roads {
        road_xml(&mut x, spec, rd);
    }
    let mut next_road = 1000;
    let mut junctions = String::new();
    for j in 0..spec.rows {
        for i in 0..spec.cols {
            junction_xml(&mut x, &mut junctions, &mut next_road, spec, &roads, (i, j));
        }
    }
    x.push_str(&junctions);
    x.push_str("</OpenDRIVE>\n");
    x
}

/// The XML declaration, the generator's notice and the `<header>` with the town's bounds.
fn header_xml(x: &mut String, spec: &TownSpec) {
    let (cx, cy) = (
        ((spec.cols - 1) as f64) * spec.spacing,
        ((spec.rows - 1) as f64) * spec.spacing,
    );
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<!-- Generated by `glad make-town` (src/map/town.rs). Do not edit by hand. -->"
    );
    let _ = writeln!(x, "<OpenDRIVE>");
    let _ = writeln!(
        x,
        "  <header revMajor=\"1\" revMinor=\"6\" name=\"glad-town\" version=\"1\" north=\"{:.1}\" south=\"{:.1}\" east=\"{:.1}\" west=\"{:.1}\" vendor=\"glad\"/>",
        cy + 20.0, -20.0, cx + 20.0, -20.0
    );
}

/// One straight road between two junctions: its links, a line geometry, and one lane section
/// with a sidewalk, `lanes` driving lanes each way and the centre line's double yellow.
fn road_xml(x: &mut String, spec: &TownSpec, rd: &RoadDef) {
    let w = spec.lane_width;
    let _ = writeln!(
        x,
        "  <road name=\"Road {}\" length=\"{:.6}\" id=\"{}\" junction=\"-1\">",
        rd.id, rd.length, rd.id
    );
    let _ = writeln!(
        x,
        "    <link>\n      <predecessor elementType=\"junction\" elementId=\"{}\"/>\n      <successor elementType=\"junction\" elementId=\"{}\"/>\n    </link>",
        spec.junction_id(rd.from.0, rd.from.1),
        spec.junction_id(rd.to.0, rd.to.1)
    );
    let _ = writeln!(
        x,
        "    <type s=\"0.0\" type=\"town\"><speed max=\"30\" unit=\"km/h\"/></type>"
    );
    let _ = writeln!(
        x,
        "    <planView>\n      <geometry s=\"0.0\" x=\"{:.6}\" y=\"{:.6}\" hdg=\"{:.9}\" length=\"{:.6}\"><line/></geometry>\n    </planView>",
        rd.start[0], rd.start[1], rd.heading, rd.length
    );
    x.push_str("    <lanes>\n      <laneSection s=\"0.0\">\n        <left>\n");
    lane_xml(
        x,
        rd.lanes as i32 + 1,
        "sidewalk",
        spec.sidewalk_width,
        "none",
        "standard",
    );
    for k in (1..=rd.lanes).rev() {
        let mark = if k == rd.lanes { "solid" } else { "broken" };
        lane_xml(x, k as i32, "driving", w, mark, "white");
    }
    x.push_str("        </left>\n        <center>\n          <lane id=\"0\" type=\"none\" level=\"false\">\n");
    x.push_str("            <roadMark sOffset=\"0.0\" type=\"solid solid\" weight=\"standard\" color=\"yellow\" width=\"0.15\" laneChange=\"none\"/>\n");
    x.push_str("          </lane>\n        </center>\n        <right>\n");
    for k in 1..=rd.lanes {
        let mark = if k == rd.lanes { "solid" } else { "broken" };
        lane_xml(x, -(k as i32), "driving", w, mark, "white");
    }
    lane_xml(
        x,
        -(rd.lanes as i32) - 1,
        "sidewalk",
        spec.sidewalk_width,
        "none",
        "standard",
    );
    x.push_str("        </right>\n      </laneSection>\n    </lanes>\n  </road>\n");
}

/// The road ends meeting at junction `node`, in road order.
fn arms_at(roads: &[RoadDef], node: (usize, usize)) -> Vec<Arm> {
    roads
        .iter()
        .filter_map(|rd| {
            let (dx, dy) = (rd.heading.cos(), rd.heading.sin());
            if rd.from == node {
                Some(Arm {
                    road: rd.id,
                    dir: [dx, dy],
                    lanes: rd.lanes,
                    starts_here: true,
                })
            } else if rd.to == node {
                Some(Arm {
                    road: rd.id,
                    dir: [-dx, -dy],
                    lanes: rd.lanes,
                    starts_here: false,
                })
            } else {
                None
            }
        })
        .collect()
}

/// The turn from an arm entering along `u_in` into arm `b`: 'S'traight, 'L'eft or 'R'ight;
/// `None` back the way it came (no U-turns).
fn turn(u_in: [f64; 2], b: &Arm) -> Option<char> {
    let dot = u_in[0] * b.dir[0] + u_in[1] * b.dir[1];
    let cross = u_in[0] * b.dir[1] - u_in[1] * b.dir[0];
    if dot > 0.9 {
        Some('S')
    } else if dot < -0.9 {
        None
    } else if cross > 0.0 {
        Some('L')
    } else {
        Some('R')
    }
}

/// Which incoming lanes of `a` connect to which outgoing lanes of `b` for turn `t` (lanes
/// counted from the centre line, 1-based): straight lane to lane; where there is a straight on,
/// the turns only from the outermost lanes; otherwise the arm's lanes split between the turns.
fn lane_pairs(
    a: &Arm,
    b: &Arm,
    t: char,
    (has_s, has_l, has_r): (bool, bool, bool),
) -> Vec<(usize, usize)> {
    match (t, has_s) {
        ('S', _) => (1..=a.lanes).map(|k| (k, k.min(b.lanes))).collect(),
        ('L', true) => vec![(1, 1)],
        ('R', true) => vec![(a.lanes, b.lanes)],
        ('L', false) => {
            let upto = if has_r { a.lanes.div_ceil(2) } else { a.lanes };
            (1..=upto).map(|k| (k, k.min(b.lanes))).collect()
        }
        _ => {
            let from = if has_l { a.lanes.div_ceil(2) + 1 } else { 1 };
            (from..=a.lanes)
                .map(|k| (k, (b.lanes + k).saturating_sub(a.lanes).max(1)))
                .collect()
        }
    }
}

/// Junction `node`'s connecting roads (appended to `x`, numbered from `next_road`) and its
/// `<junction>` record (appended to `junctions`).
fn junction_xml(
    x: &mut String,
    junctions: &mut String,
    next_road: &mut usize,
    spec: &TownSpec,
    roads: &[RoadDef],
    node: (usize, usize),
) {
    let (i, j) = node;
    let centre = spec.node(i, j);
    let arms = arms_at(roads, node);
    let jid = spec.junction_id(i, j);
    let _ = writeln!(
        junctions,
        "  <junction id=\"{jid}\" name=\"Junction ({i},{j})\">"
    );
    let mut conn_id = 0;
    for a in &arms {
        let u_in = [-a.dir[0], -a.dir[1]];
        let outs: Vec<(&Arm, char)> = arms
            .iter()
            .filter_map(|b| turn(u_in, b).map(|t| (b, t)))
            .collect();
        let has = |c: char| outs.iter().any(|(_, t)| *t == c);
        let present = (has('S'), has('L'), has('R'));
        for (b, t) in &outs {
            for (kin, kout) in lane_pairs(a, b, *t, present) {
                let road_id = *next_road;
                *next_road += 1;
                connection_xml(x, spec, centre, jid, road_id, (a, kin), (b, kout));
                let _ = writeln!(
                    junctions,
                    "    <connection id=\"{conn_id}\" incomingRoad=\"{}\" connectingRoad=\"{road_id}\" contactPoint=\"start\">\n      <laneLink from=\"{}\" to=\"-1\"/>\n    </connection>",
                    a.road, a.incoming_id(kin)
                );
                conn_id += 1;
            }
        }
    }
    junctions.push_str("  </junction>\n");
}

/// One connecting road of junction `jid` around `centre`: from incoming lane `kin` of arm `a`
/// to outgoing lane `kout` of arm `b`, one driving lane on a Hermite `paramPoly3` between the
/// two lanes' left edges.
fn connection_xml(
    x: &mut String,
    spec: &TownSpec,
    centre: [f64; 2],
    jid: usize,
    road_id: usize,
    (a, kin): (&Arm, usize),
    (b, kout): (&Arm, usize),
) {
    let w = spec.lane_width;
    let u_in = [-a.dir[0], -a.dir[1]];
    let end_in = add(centre, a.dir, spec.junction_radius);
    let end_out = add(centre, b.dir, spec.junction_radius);
    let c_in = add(end_in, right_of(u_in), (kin as f64 - 0.5) * w);
    let c_out = add(end_out, right_of(b.dir), (kout as f64 - 0.5) * w);
    let p0 = add(c_in, left_of(u_in), w / 2.0);
    let p1 = add(c_out, left_of(b.dir), w / 2.0);
    let h0 = u_in[1].atan2(u_in[0]);
    let h1 = b.dir[1].atan2(b.dir[0]);
    let rel = [p1[0] - p0[0], p1[1] - p0[1]];
    let local = [
        rel[0] * h0.cos() + rel[1] * h0.sin(),
        -rel[0] * h0.sin() + rel[1] * h0.cos(),
    ];
    let mut dth = h1 - h0;
    while dth > std::f64::consts::PI {
        dth -= std::f64::consts::TAU;
    }
    while dth <= -std::f64::consts::PI {
        dth += std::f64::consts::TAU;
    }
    let (pu, pv, length) = hermite(local, dth);
    let _ = writeln!(x, "  <road name=\"Connection {road_id}\" length=\"{length:.6}\" id=\"{road_id}\" junction=\"{jid}\">");
    let _ = writeln!(
        x,
        "    <link>\n      <predecessor elementType=\"road\" elementId=\"{}\" contactPoint=\"{}\"/>\n      <successor elementType=\"road\" elementId=\"{}\" contactPoint=\"{}\"/>\n    </link>",
        a.road, a.contact(), b.road, b.contact()
    );
    let _ = writeln!(
        x,
        "    <type s=\"0.0\" type=\"town\"><speed max=\"30\" unit=\"km/h\"/></type>"
    );
    let _ = writeln!(
        x,
        "    <planView>\n      <geometry s=\"0.0\" x=\"{:.6}\" y=\"{:.6}\" hdg=\"{:.9}\" length=\"{length:.6}\">",
        p0[0], p0[1], h0
    );
    let _ = writeln!(
        x,
        "        <paramPoly3 aU=\"{:.9}\" bU=\"{:.9}\" cU=\"{:.9}\" dU=\"{:.9}\" aV=\"{:.9}\" bV=\"{:.9}\" cV=\"{:.9}\" dV=\"{:.9}\" pRange=\"normalized\"/>",
        pu[0], pu[1], pu[2], pu[3], pv[0], pv[1], pv[2], pv[3]
    );
    x.push_str("      </geometry>\n    </planView>\n");
    x.push_str("    <lanes>\n      <laneSection s=\"0.0\">\n        <center>\n          <lane id=\"0\" type=\"none\" level=\"false\"/>\n        </center>\n        <right>\n");
    let _ = writeln!(
        x,
        "          <lane id=\"-1\" type=\"driving\" level=\"false\">\n            <link>\n              <predecessor id=\"{}\"/>\n              <successor id=\"{}\"/>\n            </link>\n            <width sOffset=\"0.0\" a=\"{w:.3}\" b=\"0.0\" c=\"0.0\" d=\"0.0\"/>\n            <roadMark sOffset=\"0.0\" type=\"none\"/>\n          </lane>",
        a.incoming_id(kin), b.outgoing_id(kout)
    );
    x.push_str("        </right>\n      </laneSection>\n    </lanes>\n  </road>\n");
}

/// The POI file of the default town: the paper's service POIs on fixed lanes.
pub fn pois_toml() -> String {
    let pois: [(&str, usize, i32, f64); 7] = [
        ("start", 1, -1, 15.0),
        ("home", 9, 1, 30.0),
        ("school", 5, -1, 40.0),
        ("gas station 1", 13, -1, 44.0),
        ("gas station 2", 17, 1, 44.0),
        ("grocery store 1", 7, -2, 50.0),
        ("grocery store 2", 3, 2, 30.0),
    ];
    let mut s = String::from(
        "# Points of interest of the built-in town, written by `glad make-town` (src/map/town.rs).\n# road: OpenDRIVE <road id>; lane: <lane id>; s: metres along the lane in its travel direction.\n",
    );
    for (name, road, lane, at) in pois {
        let _ = write!(
            s,
            "\n[[poi]]\nname = \"{name}\"\nroad = \"{road}\"\nlane = {lane}\ns = {at:.1}\n"
        );
    }
    s
}
