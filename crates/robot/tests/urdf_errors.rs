//! A malformed or unusable URDF gets a clear one-line error, never a panic.

mod common;

use rung_robot::{RobotError, RobotModel};

fn err(text: &str) -> String {
    let e = RobotModel::from_urdf_str(text).unwrap_err();
    let s = e.to_string();
    assert!(!s.contains('\n'), "one line: {s}");
    s
}

#[test]
fn truncated_xml_file() {
    let e = RobotModel::from_urdf_file(common::data("malformed.urdf")).unwrap_err();
    assert!(matches!(e, RobotError::UrdfRead { .. }));
    let s = e.to_string();
    assert!(s.starts_with("cannot read URDF ") && s.contains("malformed.urdf"), "{s}");
    assert!(!s.contains('\n'));
}

#[test]
fn missing_file() {
    let e = RobotModel::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
}

#[test]
fn structural_errors_name_the_culprit() {
    let s = err(
        r#"<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="ghost"/></joint></robot>"#,
    );
    assert!(s.contains("joint `j` names link `ghost`"), "{s}");
    let s = err(r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#);
    assert!(s.contains("2 roots (a, b)"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#,
    );
    assert!(s.contains("joint `j` is Revolute but has no <limit>"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint></robot>"#,
    );
    assert!(s.contains("zero or non-finite axis"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"><collision><geometry><mesh filename="a.stl"/></geometry></collision></link></robot>"#,
    );
    assert!(s.contains("mesh collision geometry"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"><collision><geometry><box size="1 0 1"/></geometry></collision></link></robot>"#,
    );
    assert!(s.contains("box with a size that is not positive"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    assert!(s.contains("only fixed, revolute, continuous and prismatic"), "{s}");
    let s = err(
        r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint><joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    assert!(s.contains("cycle"), "{s}");
    let s = err("not xml at all");
    assert!(s.starts_with("cannot read URDF <string>"), "{s}");
}

#[test]
fn a_name_with_a_line_break_is_quoted_escaped() {
    // Found by the `urdf` fuzz target: a link name holding line breaks (a child link
    // `left_wheel_linknt>\n\n`) was quoted as it stood, and the error ran over three lines.
    let s = err("<robot name='r'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>\
        <child link='b&#10;&#10;'/></joint></robot>");
    assert!(s.starts_with("invalid URDF <string>") && s.contains("names link `b\\n\\n`, which is not defined"), "{s}");
}
