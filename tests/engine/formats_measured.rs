//! The measured-curve reader on the layouts goniometer exports use (tests/data/measured, written
//! by hand in those layouts), each checked number by number, and its errors with line numbers.

use gonio::formats::{
    read_measured_curves, AngleReference, AngleUnit, ColumnChoice, MeasuredCsvOptions,
    MeasuredCurveError,
};

fn text(name: &str) -> String {
    String::from_utf8(crate::common::data_bytes(&format!("measured/{name}"))).unwrap()
}

fn close(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-12)
}

#[test]
fn german_semicolons_with_decimal_commas_and_a_preamble() {
    let curves = read_measured_curves(
        &text("german-semicolon.csv"),
        &MeasuredCsvOptions::default(),
    )
    .unwrap();
    assert_eq!(curves.len(), 1);
    let c = &curves[0];
    assert_eq!(c.columns, ["Winkel [°]", "Reflexion [a.u.]"]);
    assert_eq!(c.name, "Reflexion [a.u.]");
    assert!(close(
        &c.points,
        &[
            [70.0, 0.125],
            [72.5, 0.5],
            [75.0, 1.25],
            [77.5, 0.75],
            [80.0, 0.0625]
        ]
    ));
}

#[test]
fn tab_separated_value_columns_are_one_curve_each() {
    let all =
        read_measured_curves(&text("tab-columns.txt"), &MeasuredCsvOptions::default()).unwrap();
    let names: Vec<&str> = all.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["JET+", "C", "Q-"]);
    assert!(close(
        &all[0].points,
        &[[60.0, 0.1], [70.0, 0.5], [75.0, 1.0], [80.0, 0.4]]
    ));
    // The empty cell of Q- at 60 degrees is no point.
    assert!(close(
        &all[2].points,
        &[[70.0, 0.3], [75.0, 0.35], [80.0, 0.32]]
    ));
    let c_only = MeasuredCsvOptions {
        value_columns: vec![ColumnChoice::Name("c".into())],
        ..MeasuredCsvOptions::default()
    };
    let chosen = read_measured_curves(&text("tab-columns.txt"), &c_only).unwrap();
    assert_eq!(chosen.len(), 1);
    assert!(close(
        &chosen[0].points,
        &[[60.0, 0.2], [70.0, 0.4], [75.0, 0.55], [80.0, 0.45]]
    ));
}

#[test]
fn radians_are_read_from_the_header_or_when_asked() {
    let expected = [
        [1.2f64.to_degrees(), 3.0],
        [75.0, 9.0],
        [1.4f64.to_degrees(), 4.5],
    ];
    let auto = read_measured_curves(&text("radians.csv"), &MeasuredCsvOptions::default()).unwrap();
    assert!(close(&auto[0].points, &expected), "{:?}", auto[0].points);
    let forced = MeasuredCsvOptions {
        angle_unit: AngleUnit::Radians,
        ..MeasuredCsvOptions::default()
    };
    let stripped = text("radians.csv").replace("theta_rad", "theta");
    assert!(close(
        &read_measured_curves(&stripped, &forced).unwrap()[0].points,
        &expected
    ));
    // Read as degrees, 1.2 stays 1.2.
    let degrees = MeasuredCsvOptions {
        angle_unit: AngleUnit::Degrees,
        ..MeasuredCsvOptions::default()
    };
    assert_eq!(
        read_measured_curves(&text("radians.csv"), &degrees).unwrap()[0].points[0][0],
        1.2
    );
}

#[test]
fn offsets_from_the_specular_direction_become_viewing_angles() {
    let signed = MeasuredCsvOptions {
        angle_reference: AngleReference::Specular,
        incidence_deg: Some(75.0),
        ..MeasuredCsvOptions::default()
    };
    let curves = read_measured_curves(&text("specular-signed.csv"), &signed).unwrap();
    assert_eq!(curves[0].incidence_deg, Some(75.0));
    assert!(close(
        &curves[0].points,
        &[
            [65.0, 0.1],
            [70.0, 0.6],
            [75.0, 1.0],
            [80.0, 0.7],
            [85.0, 0.2]
        ]
    ));
    // Unsigned offsets are taken towards the normal: t = theta - |offset|.
    let unsigned = MeasuredCsvOptions {
        unsigned: true,
        ..signed.clone()
    };
    let curves = read_measured_curves(&text("specular-signed.csv"), &unsigned).unwrap();
    let angles: Vec<f64> = curves[0].points.iter().map(|p| p[0]).collect();
    assert_eq!(angles, [65.0, 70.0, 75.0, 70.0, 65.0]);
    // Unsigned from the normal: magnitudes on the specular side.
    let magnitudes = MeasuredCsvOptions {
        unsigned: true,
        ..MeasuredCsvOptions::default()
    };
    let curves = read_measured_curves("t,v\n-70,1\n75,2\n", &magnitudes).unwrap();
    assert_eq!(curves[0].points, vec![[70.0, 1.0], [75.0, 2.0]]);
    // Offsets past the horizon are refused with their line.
    let far = MeasuredCsvOptions {
        incidence_deg: Some(85.0),
        ..signed
    };
    assert_eq!(
        read_measured_curves(&text("specular-signed.csv"), &far),
        Err(MeasuredCurveError::AngleOutOfRange {
            line: 7,
            angle: 90.0 + 5.0
        })
    );
}

#[test]
fn an_incidence_column_gives_one_curve_per_incidence() {
    let options = MeasuredCsvOptions {
        angle_column: Some(ColumnChoice::Name("angle_deg".into())),
        incidence_column: Some(ColumnChoice::Name("incidence_deg".into())),
        ..MeasuredCsvOptions::default()
    };
    let curves = read_measured_curves(&text("incidences.csv"), &options).unwrap();
    assert_eq!(curves.len(), 2);
    assert_eq!(curves[0].incidence_deg, Some(20.0));
    assert_eq!(curves[1].incidence_deg, Some(60.0));
    assert_eq!(curves[0].name, "value");
    assert!(close(
        &curves[1].points,
        &[[55.0, 0.1], [60.0, 0.8], [65.0, 0.2]]
    ));
    // The same file with offsets from the specular direction of each row's own incidence.
    let offsets = text("incidences.csv")
        .replace("20,15,", "20,-5,")
        .replace("20,20,", "20,0,")
        .replace("20,25,", "20,5,");
    let relative = MeasuredCsvOptions {
        angle_reference: AngleReference::Specular,
        ..options
    };
    let curves = read_measured_curves(&offsets, &relative);
    // The 60-degree rows still hold absolute angles: 60 + 55 is past the horizon, on line 5.
    assert!(matches!(
        curves,
        Err(MeasuredCurveError::AngleOutOfRange { line: 5, .. })
    ));
}

#[test]
fn errors_name_the_line_and_column() {
    let text = "# run\nangle;value\n70;0,1\n71;zero\n";
    let error = read_measured_curves(text, &MeasuredCsvOptions::default()).unwrap_err();
    assert_eq!(
        error,
        MeasuredCurveError::BadNumber {
            line: 4,
            column: 1,
            name: "value".into(),
            found: "zero".into()
        }
    );
    assert!(
        error.to_string().starts_with("line 4: column 1 (value)"),
        "{error}"
    );
    let no_column = MeasuredCsvOptions {
        angle_column: Some(ColumnChoice::Index(7)),
        ..MeasuredCsvOptions::default()
    };
    let error = read_measured_curves("1,2\n", &no_column)
        .unwrap_err()
        .to_string();
    assert!(error.contains("no column \"7\""), "{error}");
    assert_eq!(
        read_measured_curves("# nothing\n\n", &MeasuredCsvOptions::default()),
        Err(MeasuredCurveError::Empty)
    );
    // Nothing here panics on damaged text.
    let whole = crate::common::data_bytes("measured/german-semicolon.csv");
    for cut in 0..whole.len() {
        let text = String::from_utf8_lossy(&whole[..cut]);
        let _ = read_measured_curves(&text, &MeasuredCsvOptions::default());
    }
}
