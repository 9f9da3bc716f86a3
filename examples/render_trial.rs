//! Renders one merge trial's instance and writes its 4 × 4 montage: `cargo run --release --features
//! render --example render_trial -- SEED OUT.png [MAP.xodr]`.

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().unwrap_or_else(|| "10".into()).parse()?;
    let out = args.next().unwrap_or_else(|| "out/render.png".into());
    let map = glad::map::Map::load_or_builtin(args.next().as_deref().map(std::path::Path::new))?;
    let trial = glad::trial::run_trial(
        &map,
        &glad::trial::TrialConfig::default(),
        glad::trial::TrialSpec {
            seed,
            road: None,
            behavior: None,
        },
    )?;
    let t = std::time::Instant::now();
    let renderer = glad::render::Renderer::new(&map, glad::render::CameraConfig::default())?;
    eprintln!(
        "renderer up in {:.2} s on {}",
        t.elapsed().as_secs_f64(),
        renderer.adapter()
    );
    let t = std::time::Instant::now();
    let images = renderer.render(&[&trial.frames])?;
    let layout = renderer.layout();
    eprintln!(
        "rendered {} views in {:.3} s",
        layout.views(),
        t.elapsed().as_secs_f64()
    );
    let rows: Vec<String> = layout
        .frame_offsets()
        .iter()
        .map(|o| format!("t{o:+}"))
        .collect();
    let caption = format!(
        "{} road {} {} — {}",
        map.name,
        trial.road,
        trial.behavior.name(),
        if trial.label { "UNSAFE" } else { "safe" }
    );
    glad::picture::write_montage(
        &images[0].rgb,
        288,
        &rows,
        &layout.cameras().iter().map(|c| c.name).collect::<Vec<_>>(),
        &caption,
        std::path::Path::new(&out),
    )?;
    Ok(())
}
