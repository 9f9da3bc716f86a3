//! Where `glad plan --estimator` and `glad sim full --estimator` take their merge-safety
//! estimates from: exported bundles, or the oracle.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// The value of `--estimator`.
#[derive(Debug, Clone, PartialEq)]
pub enum Estimates {
    /// Perfect perception: each merge is looked up in a copy of the world run ahead (μ = 0 when
    /// it turns out unsafe by the paper's label). Written `oracle`.
    Oracle,
    /// Exported bundles: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm) or one bundle.
    /// A directory that happens to be named `oracle` is written `./oracle`.
    Bundles(PathBuf),
}

impl FromStr for Estimates {
    type Err = std::convert::Infallible;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "oracle" => Estimates::Oracle,
            path => Estimates::Bundles(path.into()),
        })
    }
}

/// As given on the command line: `oracle` or the path.
impl fmt::Display for Estimates {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Estimates::Oracle => f.write_str("oracle"),
            Estimates::Bundles(p) => write!(f, "{}", p.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oracle_is_a_value_and_anything_else_a_path() {
        assert_eq!("oracle".parse(), Ok(Estimates::Oracle));
        assert_eq!(
            "./oracle".parse(),
            Ok(Estimates::Bundles("./oracle".into()))
        );
        assert_eq!("runs/b".parse::<Estimates>().unwrap().to_string(), "runs/b");
        assert_eq!(Estimates::Oracle.to_string(), "oracle");
    }
}
