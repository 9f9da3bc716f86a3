//! Library errors name the file and the problem and keep the underlying error as their source, so
//! that a binary printing the chain (`{e:#}`) shows both, once each.

use std::error::Error;
use std::path::Path;

use glad::map::{Map, MapError};
use glad::trial::{ConfigError, TrialConfig};

/// The error's own message and the messages of its sources, outermost first.
fn chain(e: &dyn Error) -> Vec<String> {
    let mut out = vec![e.to_string()];
    let mut cur = e.source();
    while let Some(s) = cur {
        out.push(s.to_string());
        cur = s.source();
    }
    out
}

/// Our message does not repeat its source's (what the source's own sources do is theirs).
fn assert_no_repeats(chain: &[String]) {
    if let [ours, source, ..] = chain {
        assert!(
            !ours.contains(source.as_str()),
            "the outer message repeats its source: {chain:?}"
        );
    }
}

#[test]
fn a_broken_map_names_the_file_and_keeps_the_importer_error() {
    let e =
        Map::from_xodr_text("this is { not xml", Path::new("broken.xodr"), "broken").unwrap_err();
    assert!(matches!(e, MapError::Import { .. }), "{e:?}");
    let c = chain(&e);
    assert!(c[0].contains("broken.xodr") && c[0].contains("not a usable OpenDRIVE map"));
    assert!(c.len() >= 2, "the importer's error is kept: {c:?}");
    assert_no_repeats(&c);
}

/// Found by `tests/fuzz.rs`: one damaged coordinate made the lane index allocate a grid over
/// kilometres of nothing (91 GB) and abort.
#[test]
fn a_map_of_impossible_extent_is_refused() {
    // The first driving lane 3,500 km wide: the lanes beyond it are pushed that far out.
    let xodr = glad::map::BUILTIN_TOWN_XODR.replacen(
        r#"<width sOffset="0.0" a="3.500""#,
        r#"<width sOffset="0.0" a="3500000.0""#,
        1,
    );
    assert_ne!(xodr, glad::map::BUILTIN_TOWN_XODR);
    let e = Map::from_xodr_text(&xodr, Path::new("huge.xodr"), "huge").unwrap_err();
    assert!(matches!(e, MapError::Extent { .. }), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("huge.xodr") && text.contains("beyond the 20 km"),
        "{text}"
    );
}

#[test]
fn a_missing_map_keeps_the_io_error() {
    let e = Map::load("/nonexistent/town.xodr").unwrap_err();
    let c = chain(&e);
    assert!(c[0].contains("/nonexistent/town.xodr"), "{c:?}");
    let io = e
        .source()
        .unwrap()
        .downcast_ref::<std::io::Error>()
        .unwrap();
    assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    assert_no_repeats(&c);
}

#[test]
fn a_config_that_is_not_toml_keeps_the_parser_error() {
    let e = TrialConfig::from_toml("x = ", Path::new("bad.toml")).unwrap_err();
    assert!(matches!(e, ConfigError::Syntax { .. }), "{e:?}");
    let c = chain(&e);
    assert!(c[0].contains("bad.toml"));
    assert!(e
        .source()
        .unwrap()
        .downcast_ref::<toml::de::Error>()
        .is_some());
    assert_no_repeats(&c);
}

#[test]
fn an_out_of_range_config_says_what_is_wrong() {
    let mut cfg = TrialConfig::default();
    cfg.trial.pre_merge_ticks = 3;
    let e = TrialConfig::from_toml(&cfg.to_toml(), Path::new("short.toml")).unwrap_err();
    assert!(matches!(e, ConfigError::Invalid { .. }), "{e:?}");
    assert!(e.to_string().contains("pre_merge_ticks"), "{e}");
}

#[test]
fn a_bad_poi_file_keeps_the_parser_error() {
    let e = glad::map::pois::parse_pois(
        "[[poi]]\nname = 3\n",
        Path::new("town.pois.toml"),
        &Map::builtin().graph,
    )
    .unwrap_err();
    assert!(matches!(e, MapError::PoiSyntax { .. }), "{e:?}");
    assert!(e.to_string().contains("town.pois.toml"));
    assert!(e.source().is_some());
}

#[cfg(feature = "planner")]
#[test]
fn a_service_request_that_is_not_toml_keeps_the_parser_error() {
    use glad::planner::{RequestError, ServiceRequest};
    let e = ServiceRequest::from_toml("start = [", "request.toml").unwrap_err();
    assert!(matches!(e, RequestError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().contains("request.toml"));
    assert_no_repeats(&chain(&e));
}

#[test]
fn a_broken_bundle_manifest_keeps_the_parser_error() {
    use glad::estimator::manifest::{BundleError, EstimatorManifest, MANIFEST_FILE};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join(MANIFEST_FILE),
        "schema = 1\nkind = \"se-ann\"\n",
    )
    .unwrap();
    let e = EstimatorManifest::load(dir.path()).unwrap_err();
    assert!(matches!(e, BundleError::Manifest { .. }), "{e:?}");
    assert!(e.to_string().contains("not an estimator manifest"));
    assert!(e
        .source()
        .unwrap()
        .downcast_ref::<toml::de::Error>()
        .is_some());
}
