//! Unit tests of the robust PI tuner (`robust_pi.rs`).

use super::*;
use crate::model::plants::Model;
use crate::tune::{CostConfig, Quiet};

fn problem(model: Model) -> Problem<'static> {
    let plant = PlantSpec {
        model,
        ..PlantSpec::default()
    };
    Problem::new(plant, CostConfig::default()).unwrap()
}

#[test]
fn print_both() {
    for m in [Model::Tf, Model::Armax] {
        let t = RobustPi::new(RobustConfig::default()).unwrap();
        let o = t.tune(&problem(m.clone()), 1, &mut Quiet).unwrap();
        println!("{m:?}: {} cost {} evals {}", o.gains, o.cost, o.evaluations);
        for l in &o.lines {
            println!("{l}");
        }
    }
}
