fn main() {
    let map = glad::map::Map::load_or_builtin(
        std::env::args().nth(2).as_deref().map(std::path::Path::new),
    )
    .unwrap();
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let cfg = glad::trial::TrialConfig::default();
    let t = std::time::Instant::now();
    let out = glad::trial::batch::run_trials(&map, &cfg, 1, n, 2, &|_| {}).unwrap();
    let s = glad::trial::batch::summarise(&map, &out, t.elapsed().as_secs_f64());
    println!(
        "count {} unsafe {:.3} c5 {:.3} coll {:.3} tps {:.1}",
        s.count, s.unsafe_share, s.unsafe_share_center5m, s.collision_share, s.trials_per_s
    );
    for o in out.iter().take(12) {
        println!(
            "{} {} {:?} coll {} gap {:.2} t {:.1} veh {}",
            o.seed, o.road, o.behavior, o.collision, o.min_gap, o.min_gap_time_s, o.vehicles
        );
    }
}
