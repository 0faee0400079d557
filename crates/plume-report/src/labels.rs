//! How the reports name an integrator and a time step, in tables, CSV and charts.

use plume_core::Integrator;

/// The integrator's name ([`Integrator::name`]), with its tolerance appended when it
/// is not the default one: `dopri5`, `dopri5(tol=1e-6)`.
pub fn integrator_label(integrator: Integrator) -> String {
    match integrator {
        Integrator::DormandPrince { tol } if tol != 1e-8 => format!("dopri5(tol={tol:e})"),
        other => other.name().to_owned(),
    }
}

/// `1/60` for a dt whose inverse is an integer, else the dt in s.
pub fn dt_label(dt: f64) -> String {
    let rate = 1.0 / dt;
    // 1e-6 relative: 1/(15·2^k) inverts to an integer to round-off, while a dt
    // typed in decimal (0.0167) is left alone.
    if (rate - rate.round()).abs() < 1e-6 * rate && rate >= 1.0 {
        format!("1/{}", rate.round())
    } else {
        format!("{dt}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dt_labels() {
        assert_eq!(dt_label(1.0 / 60.0), "1/60");
        assert_eq!(dt_label(1.0 / 3840.0), "1/3840");
        assert_eq!(dt_label(0.0167), "0.0167");
        assert_eq!(dt_label(2.0), "2");
    }

    #[test]
    fn integrator_labels_show_a_non_default_tolerance() {
        assert_eq!(integrator_label(Integrator::Rk4), "rk4");
        assert_eq!(
            integrator_label(Integrator::DormandPrince { tol: 1e-8 }),
            "dopri5"
        );
        assert_eq!(
            integrator_label(Integrator::DormandPrince { tol: 1e-6 }),
            "dopri5(tol=1e-6)"
        );
    }
}
