//! BVH parser: the two CMU files, hand-written files for every error, line endings, and a
//! deterministic mutation loop showing that no input makes the parser panic.

use quatlanes_assets::bvh::{self, Bvh, BvhError, Channel, MAX_CHANNELS_PER_JOINT, MAX_FRAMES};

const F131_01: &str = include_str!("../data/131_01.bvh");
const F131_03: &str = include_str!("../data/131_03.bvh");

/// The text for a failure message (short inputs only).
fn excerpt(text: &str) -> &str {
    if text.len() <= 2000 { text } else { "(long input)" }
}

fn ok(text: &str) -> Bvh {
    match bvh::parse(text) {
        Ok(b) => b,
        Err(e) => panic!("unexpected error: {e}\n--- input ---\n{}", excerpt(text)),
    }
}

fn err(text: &str) -> BvhError {
    match bvh::parse(text) {
        Ok(_) => panic!("expected an error\n--- input ---\n{}", excerpt(text)),
        Err(e) => e,
    }
}

/// Asserts that `text` fails at `line` with a message containing `needle`, and that it fails
/// identically with CRLF and lone-CR line endings.
#[track_caller]
fn fails(text: &str, line: usize, needle: &str) {
    let e = err(text);
    assert_eq!(e.line, line, "wrong line for: {e}\n--- input ---\n{}", excerpt(text));
    assert!(e.message.contains(needle), "message lacks {needle:?}: {e}");
    assert_eq!(e.to_string(), format!("line {line}: {}", e.message));
    assert_eq!(err(&text.replace('\n', "\r\n")), e, "CRLF differs");
    assert_eq!(err(&text.replace('\n', "\r")), e, "CR differs");
}

// ----------------------------------------------------------------------------------------
// The real files

const ZXY_JOINTS: [&str; 12] = [
    "LeftShoulder",
    "LeftElbow",
    "LeftWrist",
    "lhand",
    "LFingers",
    "LThumb",
    "RightShoulder",
    "RightElbow",
    "RightWrist",
    "rhand",
    "RFingers",
    "RThumb",
];

const ZERO_OFFSET_JOINTS: [&str; 11] = [
    "Hips",
    "LHipJoint",
    "RHipJoint",
    "lowerback",
    "lowerneck",
    "LeftCollar",
    "lhand",
    "LThumb",
    "RightCollar",
    "rhand",
    "RThumb",
];

const END_SITE_JOINTS: [&str; 7] =
    ["LeftToe", "RightToe", "Head", "LFingers", "LThumb", "RFingers", "RThumb"];

/// Frame `index`'s values read straight from the text (the lines after `Frame Time:`).
fn frame_from_text(text: &str, index: usize) -> Vec<f32> {
    let mut lines = text.lines().skip_while(|l| !l.starts_with("Frame Time:"));
    lines.next();
    let line = lines.nth(index).expect("frame line");
    line.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

fn joint<'a>(b: &'a Bvh, name: &str) -> (usize, &'a bvh::Joint) {
    b.joints.iter().enumerate().find(|(_, j)| j.name == name).expect(name)
}

fn check_cmu(text: &str, frames: usize) {
    let b = ok(text);
    assert_eq!(b.joints.len(), 31);
    assert_eq!(b.channel_count, 96);
    assert_eq!(b.frame_count, frames);
    assert_eq!(b.motion.len(), frames * 96);
    assert_eq!(b.frame_time, 0.0083333);

    let root = &b.joints[0];
    assert_eq!(root.name, "Hips");
    assert_eq!(root.parent, None);
    assert_eq!(root.first_channel, 0);
    use Channel::*;
    assert_eq!(root.channels, [Xposition, Yposition, Zposition, Zrotation, Yrotation, Xrotation]);
    assert_eq!(root.position_columns(), [Some(0), Some(1), Some(2)]);
    let e = root.euler().unwrap();
    assert_eq!((e.order, e.columns), (['Z', 'Y', 'X'], [3, 4, 5]));
    assert_eq!(b.joints.iter().filter(|j| j.parent.is_none()).count(), 1);

    // Hierarchy: parents first, channels contiguous in file order, 3 for every other joint.
    let mut next_channel = 0;
    for (i, j) in b.joints.iter().enumerate() {
        if i > 0 {
            assert!(j.parent.unwrap() < i, "{}", j.name);
            assert_eq!(j.channels.len(), 3, "{}", j.name);
        }
        assert_eq!(j.first_channel, next_channel, "{}", j.name);
        next_channel += j.channels.len();
    }
    let parent = |name: &str| b.joints[joint(&b, name).1.parent.unwrap()].name.as_str();
    assert_eq!(parent("LHipJoint"), "Hips");
    assert_eq!(parent("LeftHip"), "LHipJoint");
    assert_eq!(parent("LeftToe"), "LeftAnkle");
    assert_eq!(parent("LeftCollar"), "Chest2");
    assert_eq!(parent("LThumb"), "LeftWrist"); // a sibling of lhand, not its child
    assert_eq!(parent("RThumb"), "RightWrist");
    assert_eq!(parent("LFingers"), "lhand");
    assert_eq!(b.joints[30].name, "RThumb");

    // Rotation orders.
    let (mut zyx, mut zxy) = (0, 0);
    for j in &b.joints {
        let e = j.euler().unwrap();
        let axes: Vec<char> = j.rotation_channels().map(|(a, _)| a).collect();
        assert_eq!(axes, e.order);
        let first_rot = j.first_channel + j.channels.len() - 3;
        assert_eq!(e.columns, [first_rot, first_rot + 1, first_rot + 2]);
        match e.order {
            ['Z', 'Y', 'X'] => {
                zyx += 1;
                assert!(!ZXY_JOINTS.contains(&j.name.as_str()), "{}", j.name);
            }
            ['Z', 'X', 'Y'] => {
                zxy += 1;
                assert!(ZXY_JOINTS.contains(&j.name.as_str()), "{}", j.name);
            }
            o => panic!("{}: order {o:?}", j.name),
        }
    }
    assert_eq!((zyx, zxy), (19, 12));

    // Offsets.
    let zero: Vec<&str> =
        b.joints.iter().filter(|j| j.offset == [0.0; 3]).map(|j| j.name.as_str()).collect();
    assert_eq!(zero, ZERO_OFFSET_JOINTS);
    assert_eq!(joint(&b, "LeftHip").1.offset, [1.24777, -1.64261, 0.71711]);
    assert_eq!(joint(&b, "LeftElbow").1.offset, [0.0, -4.25106, 0.0]); // an LF-only line

    // End Sites.
    let ends: Vec<&str> =
        b.joints.iter().filter(|j| j.end_site.is_some()).map(|j| j.name.as_str()).collect();
    assert_eq!(ends, END_SITE_JOINTS);
    let toe = joint(&b, "LeftToe").1.end_site.unwrap();
    assert_eq!(toe, [0.0, -0.0, 1.13491]);
    assert!(toe[1].is_sign_negative(), "`-0.00000` keeps its sign");
    assert_eq!(joint(&b, "LThumb").1.end_site.unwrap(), [0.0, -0.53844, 0.53844]);

    // Motion: first, second and last frames equal the text.
    for f in [0, 1, frames - 1] {
        assert_eq!(b.frame(f).unwrap(), frame_from_text(text, f).as_slice(), "frame {f}");
    }
    assert!(b.frame(frames).is_none());
    let (lhand, _) = joint(&b, "lhand");
    let lhand_first = b.joints[lhand].first_channel;
    assert_eq!(b.joint_channels(lhand, 0).unwrap(), &b.motion[lhand_first..lhand_first + 3]);
    assert!(b.joint_channels(31, 0).is_none());
    assert!(b.joint_channels(0, frames).is_none());
    let row0 = b.frame(0).unwrap();
    assert_eq!(b.local_translation(0, 0).unwrap(), [row0[0], row0[1], row0[2]]);
    let (left_hip, _) = joint(&b, "LeftHip");
    assert_eq!(b.local_translation(left_hip, 0).unwrap(), [1.24777, -1.64261, 0.71711]);
    assert_eq!(b.euler_degrees(0, 0).unwrap(), [row0[3], row0[4], row0[5]]);
}

#[test]
fn cmu_131_01() {
    check_cmu(F131_01, 994);
    let b = ok(F131_01);
    // "5.2300 16.9002 -33.8986 -5.4029 9.8098 10.4956 0.0000 ..." begins the first frame.
    assert_eq!(&b.motion[..7], &[5.23, 16.9002, -33.8986, -5.4029, 9.8098, 10.4956, 0.0]);
}

#[test]
fn cmu_131_03() {
    check_cmu(F131_03, 1102);
    let first = frame_from_text(F131_03, 0);
    assert_eq!(ok(F131_03).motion[..96], first[..]);
}

#[test]
fn cmu_files_are_mixed_line_endings_and_parse_the_same_normalised() {
    assert!(F131_01.contains("\r\n") && F131_01.contains("Yrotation\n"));
    let b = ok(F131_01);
    let lf = F131_01.replace("\r\n", "\n");
    assert_eq!(ok(&lf), b);
    assert_eq!(ok(&lf.replace('\n', "\r\n")), b);
    assert_eq!(ok(&lf.replace('\n', "\r")), b);
    assert_eq!(ok(&lf.replace('\t', " ")), b);
}

#[test]
fn parse_bytes_matches_parse() {
    assert_eq!(bvh::parse_bytes(F131_03.as_bytes()).unwrap(), ok(F131_03));
}

// ----------------------------------------------------------------------------------------
// Small hand-written files

/// Line numbers are those of the text (1-based).
const SMALL: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 5.5 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 3 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: .0083333
0 35 0 10 0 0 0 0 0
1 36 -0.0 11 1e-3 0 0 5 +2
";

/// SMALL with its 1-based line `n` replaced by `with` (which may hold several lines or none).
fn edit(n: usize, with: &str) -> String {
    let mut lines: Vec<&str> = SMALL.lines().collect();
    if with.is_empty() {
        lines.remove(n - 1);
    } else {
        lines[n - 1] = with;
    }
    lines.join("\n") + "\n"
}

/// The first `n` lines of SMALL.
fn head(n: usize) -> String {
    SMALL.lines().take(n).collect::<Vec<_>>().join("\n")
}

#[test]
fn small_file() {
    let b = ok(SMALL);
    assert_eq!(b.joints.len(), 2);
    assert_eq!(b.channel_count, 9);
    assert_eq!(b.frame_count, 2);
    assert_eq!(b.frame_time, 0.0083333);
    let spine = &b.joints[1];
    assert_eq!(spine.name, "Spine");
    assert_eq!(spine.parent, Some(0));
    assert_eq!(spine.offset, [0.0, 5.5, 0.0]);
    assert_eq!(spine.first_channel, 6);
    assert_eq!(spine.end_site, Some([0.0, 3.0, 0.0]));
    assert_eq!(b.joints[0].end_site, None);
    let e = spine.euler().unwrap();
    assert_eq!((e.order, e.columns), (['Z', 'X', 'Y'], [6, 7, 8]));
    assert_eq!(b.frame(1).unwrap(), &[1.0, 36.0, -0.0, 11.0, 0.001, 0.0, 0.0, 5.0, 2.0]);
    assert!(b.frame(1).unwrap()[2].is_sign_negative());
    assert_eq!(b.joint_channels(1, 1).unwrap(), &[0.0, 5.0, 2.0]);
    assert_eq!(b.euler_degrees(1, 1).unwrap(), [0.0, 5.0, 2.0]);
    assert_eq!(b.local_translation(0, 1).unwrap(), [1.0, 36.0, -0.0]);
    assert_eq!(b.local_translation(1, 1).unwrap(), [0.0, 5.5, 0.0]);
    assert_eq!(b.frame(2), None);
}

#[test]
fn line_endings_tabs_and_bom_do_not_matter() {
    let b = ok(SMALL);
    assert_eq!(ok(&SMALL.replace('\n', "\r\n")), b);
    assert_eq!(ok(&SMALL.replace('\n', "\r")), b);
    assert_eq!(ok(&SMALL.replace('\t', "")), b);
    assert_eq!(ok(&SMALL.replace('\t', "  \t ")), b);
    assert_eq!(ok(&format!("\u{feff}{SMALL}")), b);
    // All on one line: the layout is free.
    assert_eq!(ok(&SMALL.replace('\n', " ")), b);
    // Mixed endings line by line, as in the CMU files.
    let mixed: String = SMALL
        .lines()
        .enumerate()
        .map(|(i, l)| if i % 2 == 0 { format!("{l}\r\n") } else { format!("{l}\n") })
        .collect();
    assert_eq!(ok(&mixed), b);
    // No final line break.
    assert_eq!(ok(SMALL.trim_end()), b);
}

#[test]
fn number_forms() {
    let b = ok(&edit(19, ".5 -.5 -0.0 1e-3 1E3 +2 0. 00.25 -1.5e+2"));
    assert_eq!(b.frame(0).unwrap(), &[0.5, -0.5, -0.0, 0.001, 1000.0, 2.0, 0.0, 0.25, -150.0]);
}

#[test]
fn names_with_spaces_and_brace_on_the_name_line() {
    let b =
        ok(&edit(6, "\tJOINT Left Upper Arm {")
            .replace("\t{\n\t\tOFFSET 0 5.5", "\t\tOFFSET 0 5.5"));
    assert_eq!(b.joints[1].name, "Left Upper Arm");
    assert_eq!(b.joints[1].offset, [0.0, 5.5, 0.0]);
}

#[test]
fn several_roots() {
    let text = "HIERARCHY
ROOT A
{
OFFSET 1 2 3
CHANNELS 3 Xposition Yposition Zposition
}
ROOT B
{
OFFSET 0 0 0
CHANNELS 1 Yrotation
JOINT C
{
OFFSET 0 1 0
}
}
MOTION
Frames: 1
Frame Time: 0.1
1 2 3 90
";
    let b = ok(text);
    let parents: Vec<_> = b.joints.iter().map(|j| j.parent).collect();
    assert_eq!(parents, [None, None, Some(1)]);
    assert_eq!(b.channel_count, 4);
    assert_eq!(b.joints[1].first_channel, 3);
    assert_eq!(b.joints[2].first_channel, 4);
    assert!(b.joints[2].channels.is_empty());
    assert_eq!(b.joint_channels(2, 0).unwrap(), &[] as &[f32]);
    assert_eq!(b.local_translation(0, 0).unwrap(), [2.0, 4.0, 6.0]);
    // One rotation channel: no Euler order, but a one-factor product.
    assert!(b.joints[1].euler().is_none());
    assert_eq!(b.joints[1].rotation_channels().collect::<Vec<_>>(), [('Y', 3)]);
    assert_eq!(b.euler_degrees(1, 0), None);
}

#[test]
fn odd_channel_lists_are_representable() {
    let text = "HIERARCHY
ROOT R
{
OFFSET 0 0 0
CHANNELS 5 Xrotation Xposition Yrotation Xrotation Xposition
JOINT Two
{
OFFSET 0 1 0
CHANNELS 2 Zrotation Xrotation
}
JOINT None
{
OFFSET 0 1 0
CHANNELS 0
}
JOINT Four
{
OFFSET 0 1 0
CHANNELS 4 Zrotation Xrotation Yrotation Zrotation
}
}
MOTION
Frames: 1
Frame Time: 0
1 2 3 4 5 6 7 8 9 10 11
";
    let b = ok(text);
    let rot = |j: usize| b.joints[j].rotation_channels().collect::<Vec<_>>();
    // Repeated axis, positions interleaved.
    assert_eq!(rot(0), [('X', 0), ('Y', 2), ('X', 3)]);
    assert!(b.joints[0].euler().is_none());
    assert_eq!(b.joints[0].position_columns(), [Some(1), None, None]);
    assert_eq!(b.local_translation(0, 0).unwrap(), [2.0 + 5.0, 0.0, 0.0]);
    assert_eq!(rot(1), [('Z', 5), ('X', 6)]);
    assert!(b.joints[1].euler().is_none());
    assert!(rot(2).is_empty());
    assert!(b.joints[2].euler().is_none());
    assert_eq!(rot(3), [('Z', 7), ('X', 8), ('Y', 9), ('Z', 10)]);
    assert!(b.joints[3].euler().is_none());
    assert_eq!(b.frame_time, 0.0);
}

#[test]
fn zero_frames_and_no_channels() {
    let b = ok(&head(16).replace("MOTION", "MOTION\nFrames: 0\nFrame Time: 1"));
    assert_eq!((b.frame_count, b.motion.len()), (0, 0));
    assert_eq!(b.frame(0), None);
    let b = ok("HIERARCHY ROOT a { OFFSET 0 0 0 } MOTION Frames: 3 Frame Time: 1");
    assert_eq!((b.frame_count, b.channel_count, b.motion.len()), (3, 0, 0));
    assert_eq!(b.frame(2).unwrap(), &[] as &[f32]);
    assert_eq!(b.frame(3), None);
}

#[test]
fn deep_nesting_uses_no_recursion() {
    const DEPTH: usize = 200_000;
    let mut text = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for _ in 0..DEPTH {
        text.push_str("JOINT j { OFFSET 0 1 0 CHANNELS 1 Zrotation\n");
    }
    let unclosed = text.clone();
    text.push_str(&"} ".repeat(DEPTH + 1));
    text.push_str("\nMOTION\nFrames: 1\nFrame Time: 1\n");
    let mut values = "0 ".repeat(DEPTH + 1);
    values.push('\n');
    text.push_str(&values);
    let b = ok(&text);
    assert_eq!(b.joints.len(), DEPTH + 1);
    assert_eq!(b.joints[DEPTH].parent, Some(DEPTH - 1));
    assert_eq!(b.channel_count, DEPTH + 1);
    drop(b);
    let e = err(&unclosed);
    assert_eq!(e.line, DEPTH + 5);
    assert!(e.message.contains("unexpected end of input"), "{e}");
    assert!(e.message.contains(&format!("opened at line {}", DEPTH + 5)), "{e}");
}

#[test]
fn error_trait_and_display() {
    let e: Box<dyn std::error::Error> = Box::new(err(&edit(8, "\t\tOFFSET 0 x 0")));
    assert_eq!(e.to_string(), "line 8: unparsable number `x` (OFFSET of joint `Spine`)");
}

// ----------------------------------------------------------------------------------------
// Every error, with its line

#[test]
fn error_empty_and_start() {
    fails("", 1, "empty input");
    fails(" \n\t\n  \n", 1, "empty input");
    fails("\nROOT Hips\n", 2, "expected `HIERARCHY`");
    fails("hierarchy\n", 1, "expected `HIERARCHY`");
    fails("HIERARCHY\n", 1, "unexpected end of input: expected `ROOT` or `MOTION`");
    fails("HIERARCHY\n\nJOINT a\n", 3, "expected `ROOT` or `MOTION`, found `JOINT`");
    fails("HIERARCHY\nMOTION\n", 2, "MOTION before any ROOT");
}

#[test]
fn error_joint_headers_and_braces() {
    fails(&edit(2, "ROOT"), 2, "ROOT without a name");
    fails(&edit(6, "\tJOINT"), 6, "JOINT without a name");
    fails(&edit(7, ""), 7, "expected `{` after JOINT `Spine`, found `OFFSET`");
    fails(&edit(3, "("), 3, "expected `{` after ROOT `Hips`, found `(`");
    // Missing `}` of the root: MOTION inside it.
    fails(&edit(15, ""), 15, "unexpected `MOTION` in joint `Hips`");
    fails(&edit(15, ""), 15, "missing `}`?");
    // Truncated inside the hierarchy.
    fails(
        &head(13),
        13,
        "unexpected end of input: expected `}` closing joint `Spine` (opened at line 6)",
    );
    fails(&head(14), 14, "closing joint `Hips` (opened at line 2)");
    fails(&head(15), 15, "unexpected end of input: expected `ROOT` or `MOTION`");
    fails(&edit(14, "\t}\n}\n}"), 16, "expected `ROOT` or `MOTION`, found `}`");
    fails(&edit(8, "\t\t{"), 8, "unexpected `{` in joint `Spine`");
}

#[test]
fn error_unexpected_tokens() {
    fails(&edit(8, "\t\tFOO 0 5 0"), 8, "unexpected `FOO` in joint `Spine`");
    fails(&edit(8, "\t\tOFFSET 0 5 0 7"), 8, "unexpected `7` in joint `Spine`");
    fails(&edit(8, "\t\tOFFSET 0 5 0 7"), 8, "wrong count of OFFSET values?");
    fails(&edit(10, "\t\tEnd"), 11, "expected `Site` after `End` in joint `Spine`, found `{`");
    fails(&edit(10, "\t\tend site"), 10, "unexpected `end`");
    fails(&edit(4, "\toffset 0 0 0"), 4, "unexpected `offset` in joint `Hips`");
    let long = format!("\t{}", "Ж".repeat(100));
    let e = err(&edit(4, &long));
    assert_eq!(e.line, 4);
    assert!(e.message.contains(&format!("`{}…`", "Ж".repeat(40))), "{e}");
    fails(&edit(4, "\t\u{1}"), 4, "unexpected `\\u{1}`");
}

#[test]
fn error_offsets() {
    fails(&edit(8, "\t\tOFFSET 0 abc 0"), 8, "unparsable number `abc` (OFFSET of joint `Spine`)");
    fails(
        &edit(8, "\t\tOFFSET 0 nan 0"),
        8,
        "`nan` (OFFSET of joint `Spine`) is not a finite number",
    );
    fails(&edit(8, "\t\tOFFSET 0 inf 0"), 8, "is not a finite number");
    fails(&edit(8, "\t\tOFFSET 0 1e39 0"), 8, "within the f32 range");
    fails(
        &edit(8, "\t\tOFFSET 0 5"),
        8,
        "OFFSET of joint `Spine` has 2 number(s), expected 3 (then `CHANNELS` at line 9)",
    );
    fails(&edit(8, "\t\tOFFSET"), 8, "has 0 number(s)");
    fails(&edit(8, ""), 9, "joint `Spine` has no OFFSET before its End Site");
    fails(&edit(4, ""), 5, "joint `Hips` has no OFFSET before its first child");
    fails(&edit(9, "\t\tOFFSET 1 1 1"), 9, "second OFFSET in joint `Spine`");
    fails(
        "HIERARCHY\nROOT a\n{\nCHANNELS 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n",
        5,
        "joint `a` has no OFFSET",
    );
    fails(
        &head(8).replace("5.5 0", "5.5"),
        8,
        "unexpected end of input: expected OFFSET value 3 of 3",
    );
}

#[test]
fn error_channels() {
    // Fewer names than the count: reported on the CHANNELS line.
    fails(
        &edit(9, "\t\tCHANNELS 3 Zrotation Xrotation"),
        9,
        "CHANNELS 3 of joint `Spine` lists only 2 channel name(s), then `End` (line 10)",
    );
    fails(
        &edit(5, "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation\n\t0"),
        5,
        "lists only 5",
    );
    // More names than the count.
    fails(
        &edit(9, "\t\tCHANNELS 2 Zrotation Xrotation Yrotation"),
        9,
        "unexpected `Yrotation` in joint `Spine`",
    );
    fails(
        &edit(9, "\t\tCHANNELS 2 Zrotation Xrotation Yrotation"),
        9,
        "more channel names than the CHANNELS count?",
    );
    fails(
        &edit(9, "\t\tCHANNELS 3 Zrotation Xrotation Wrotation"),
        9,
        "unknown channel name `Wrotation` in joint `Spine`",
    );
    fails(
        &edit(9, "\t\tCHANNELS 3 Zrotation Xrotation yrotation"),
        9,
        "unknown channel name `yrotation`",
    );
    fails(
        &edit(9, "\t\tCHANNELS 3 Zrotation Xrotation Xscale"),
        9,
        "unknown channel name `Xscale`",
    );
    fails(
        &edit(9, "\t\tCHANNELS three"),
        9,
        "expected a non-negative integer (CHANNELS of joint `Spine`), found `three`",
    );
    fails(&edit(9, "\t\tCHANNELS -1 Zrotation"), 9, "non-negative integer");
    fails(&edit(9, "\t\tCHANNELS 3.0 Zrotation"), 9, "non-negative integer");
    let too_many = format!("\t\tCHANNELS {} Zrotation", MAX_CHANNELS_PER_JOINT + 1);
    fails(&edit(9, &too_many), 9, "more than 16 channels");
    fails(&edit(9, "\t\tCHANNELS 99999999999999999999999999 Zrotation"), 9, "is too large");
    fails(
        &edit(9, "\t\tCHANNELS 1 Zrotation\n\t\tCHANNELS 1 Zrotation"),
        10,
        "second CHANNELS in joint `Spine`",
    );
    fails(&edit(13, "\t\t}\n\t\tCHANNELS 0"), 14, "second CHANNELS in joint `Spine`");
    fails(
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Site { OFFSET 0 1 0 }\nCHANNELS 1 Xrotation\n}\n",
        6,
        "CHANNELS of joint `a` after its first child",
    );
    fails(
        &head(9).replace("Xrotation Yrotation", "Xrotation"),
        9,
        "unexpected end of input: expected channel name 3 of 3",
    );
}

#[test]
fn error_end_sites() {
    fails(
        &edit(12, "\t\t\tCHANNELS 0"),
        12,
        "expected `OFFSET` in the End Site of joint `Spine`, found `CHANNELS`",
    );
    fails(
        &edit(12, "\t\t\tOFFSET 0 3 0 CHANNELS 0"),
        12,
        "expected `}` closing the End Site of joint `Spine`",
    );
    fails(
        &edit(11, "\t\tOFFSET 0 3 0"),
        11,
        "expected `{` after `End Site` in joint `Spine`, found `OFFSET`",
    );
    fails(
        &edit(13, "\t\t}\n\t\tEnd Site { OFFSET 0 0 0 }"),
        14,
        "second End Site in joint `Spine`",
    );
}

#[test]
fn error_motion_header() {
    fails(&edit(17, "Frames 2"), 17, "expected `Frames:` after MOTION, found `Frames`");
    fails(&edit(17, "Frames: two"), 17, "expected a non-negative integer (Frames:), found `two`");
    fails(&edit(17, "Frames: -2"), 17, "non-negative integer");
    fails(&edit(17, "Frames: 2.5"), 17, "non-negative integer");
    fails(&edit(17, "Frames: 999999999999"), 17, &format!("more than the limit of {MAX_FRAMES}"));
    fails(&edit(17, "Frames: 99999999999999999999999999"), 17, "is too large");
    // Within the limit but far more than the rest of the input can hold: nothing allocated.
    fails(
        &edit(17, "Frames: 1000000"),
        17,
        "needs 9000000 numbers, more than the rest of the input can hold",
    );
    fails(&edit(18, "Frame Time .0083333"), 18, "expected `Time:` after `Frame`, found `Time`");
    fails(&edit(18, "FrameTime: .0083333"), 18, "expected `Frame` (`Frame Time:`) after `Frames:`");
    fails(&edit(18, "Frame Time: abc"), 18, "unparsable number `abc` (Frame Time)");
    fails(&edit(18, "Frame Time: -1"), 18, "must be finite and not negative");
    fails(&edit(18, "Frame Time: inf"), 18, "must be finite");
    fails(&head(16), 16, "unexpected end of input: expected `Frames:` after MOTION");
    fails(&head(17), 17, "unexpected end of input: expected `Frame` (`Frame Time:`)");
    fails(
        &(head(17) + "\nFrame Time:"),
        18,
        "unexpected end of input: expected a number (Frame Time)",
    );
}

#[test]
fn error_motion_values() {
    // A short line (one frame per line): reported there.
    fails(
        &edit(19, "0 35 0 10 0 0 0 0"),
        19,
        "this line holds 8 value(s) but a frame has 9 channels",
    );
    fails(&edit(20, "1 36 -0.0 11 1e-3 0 0 5"), 20, "this line holds 8 value(s)");
    fails(&edit(20, "1 36 -0.0 11 1e-3 0 0 5"), 20, "Frames: 2 × 9 channels = 18 numbers expected");
    // A long line.
    fails(&edit(19, "0 35 0 10 0 0 0 0 0 7"), 19, "this line holds 10 value(s)");
    fails(
        &edit(20, "1 36 -0.0 11 1e-3 0 0 5 +2 7"),
        20,
        "more MOTION numbers than expected, from `7` on",
    );
    // A whole frame missing or extra.
    let one_frame = head(18) + "\n0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25\n";
    fails(
        &one_frame,
        19,
        "unexpected end of input after 9 MOTION numbers (1 full frames; Frames: 2",
    );
    // So little left that the count cannot be right (checked before allocating).
    fails(&head(19), 17, "needs 18 numbers, more than the rest of the input can hold");
    fails(&head(18), 17, "needs 18 numbers, more than the rest of the input can hold");
    fails(
        &(head(18) + "\n1 2 3 4 5 6 7 8 9 1.25 1.25 1.25 1.25 1.25"),
        19,
        "this line holds 14 value(s)",
    );
    fails(
        &edit(20, "1 36 -0.0 11 1e-3 0 0 5 +2\n0 0 0 0 0 0 0 0 0"),
        21,
        "more MOTION numbers than expected, from `0` on",
    );
    // Bad numbers.
    fails(&edit(19, "0 35 0 10 0 0 0 x 0"), 19, "unparsable number `x` (MOTION value)");
    fails(
        &edit(20, "1 36 -0.0 11 nan 0 0 5 +2"),
        20,
        "`nan` (MOTION value) is not a finite number",
    );
    fails(&edit(20, "1 36 -0.0 11 1,5 0 0 5 +2"), 20, "unparsable number `1,5`");
    fails(&edit(20, "1 36 -0.0 11 1.5 0 0 5 +2 MOTION"), 20, "more MOTION numbers");
    // No channels but values.
    fails(
        "HIERARCHY ROOT a { OFFSET 0 0 0 } MOTION Frames: 1 Frame Time: 1\n0",
        2,
        "more MOTION numbers",
    );
    // The layout is free when the total is right (values wrapped across lines).
    let b = ok(&SMALL.replace("0 35 0 10 0 0 0 0 0\n1 36", "0 35 0 10 0 0 0 0\n0 1 36"));
    assert_eq!(b, ok(SMALL));
}

#[test]
fn error_non_utf8() {
    let mut bytes = SMALL.as_bytes().to_vec();
    let at = SMALL.find("Spine").unwrap();
    bytes[at] = 0xff;
    let e = bvh::parse_bytes(&bytes).unwrap_err();
    assert_eq!(e.line, 6);
    assert!(e.message.contains("invalid UTF-8"), "{e}");
    let crlf = SMALL.replace('\n', "\r\n");
    let mut bytes = crlf.as_bytes().to_vec();
    let at = crlf.find("Spine").unwrap();
    bytes[at] = 0xc3; // truncated two-byte sequence
    assert_eq!(bvh::parse_bytes(&bytes).unwrap_err().line, 6);
    assert_eq!(bvh::parse_bytes(&[0xff]).unwrap_err().line, 1);
    assert_eq!(bvh::parse_bytes(b"").unwrap_err().line, 1);
}

// ----------------------------------------------------------------------------------------
// Never a panic

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
}

/// Invariants of every successful parse, and the helpers on every index.
fn check_invariants(b: &Bvh) {
    assert_eq!(b.motion.len(), b.frame_count * b.channel_count);
    let mut next = 0;
    for (i, j) in b.joints.iter().enumerate() {
        if let Some(p) = j.parent {
            assert!(p < i);
        }
        assert_eq!(j.first_channel, next);
        next += j.channels.len();
        let _ = (j.euler(), j.position_columns(), j.rotation_channels().count());
    }
    assert_eq!(next, b.channel_count);
    for f in [0, 1, b.frame_count.saturating_sub(1), b.frame_count, usize::MAX] {
        let _ = b.frame(f);
        for j in [0, b.joints.len().saturating_sub(1), b.joints.len(), usize::MAX] {
            let _ = (b.joint_channels(j, f), b.local_translation(j, f), b.euler_degrees(j, f));
        }
    }
}

const DICTIONARY: [&[u8]; 24] = [
    b"{",
    b"}",
    b"JOINT x",
    b"ROOT r",
    b"End Site",
    b"OFFSET",
    b"CHANNELS",
    b"CHANNELS 3",
    b"Zrotation",
    b"Xposition",
    b"MOTION",
    b"Frames:",
    b"Frames: 99999999999",
    b"Frame Time:",
    b"nan",
    b"-inf",
    b"1e999",
    b"-0.0",
    b".5",
    b"\r\n",
    b"\n",
    b"\r",
    b"\xff",
    b"\xe2\x82",
];

fn mutate(rng: &mut XorShift, input: &[u8]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        let at = rng.below(len + 1);
        match rng.below(7) {
            0 => v.truncate(at),
            1 if at < len => v[at] = rng.next() as u8,
            2 => v.insert(at, rng.next() as u8),
            3 => {
                let end = (at + rng.below(64)).min(len);
                v.drain(at..end);
            }
            4 => {
                let end = (at + rng.below(256)).min(len);
                let chunk = v[at..end].to_vec();
                let to = rng.below(v.len() + 1);
                v.splice(to..to, chunk);
            }
            5 => {
                let word = DICTIONARY[rng.below(DICTIONARY.len())];
                v.splice(at..at, [b" ", word, b" "].concat());
            }
            _ => {
                // Replace one whitespace-separated token by a dictionary word.
                let start = (at..len).find(|&i| v[i].is_ascii_whitespace()).unwrap_or(len);
                let end = (start + 1..len).find(|&i| v[i].is_ascii_whitespace()).unwrap_or(len);
                let word = DICTIONARY[rng.below(DICTIONARY.len())];
                v.splice(start.min(end)..end, [b" ", word].concat());
            }
        }
    }
    v
}

/// The CMU hierarchy with its first three frames (small enough to mutate many times).
fn cmu_excerpt() -> String {
    let end = F131_01.find("Frame Time:").unwrap();
    let mut lines = F131_01[end..].split_inclusive('\n');
    let mut s = F131_01[..end].replace("Frames: 994", "Frames: 3");
    for _ in 0..4 {
        s.push_str(lines.next().unwrap());
    }
    s.trim_end().to_string()
}

#[test]
fn excerpt_parses() {
    let b = ok(&cmu_excerpt());
    assert_eq!((b.joints.len(), b.frame_count), (31, 3));
    assert_eq!(b.motion[..], ok(F131_01).motion[..3 * 96]);
}

#[test]
fn every_prefix_of_small_files_is_an_error_never_a_panic() {
    let excerpt = cmu_excerpt();
    let crlf = SMALL.replace('\n', "\r\n");
    for text in [SMALL, crlf.as_str(), excerpt.as_str()] {
        let bytes = text.as_bytes();
        // Every prefix that ends before the last value is incomplete.
        let last_value = text.trim_end().rfind(char::is_whitespace).unwrap();
        for n in 0..=bytes.len() {
            let r = bvh::parse_bytes(&bytes[..n]);
            if n <= last_value {
                let e = r.expect_err("a truncated file parsed");
                assert!(
                    e.line >= 1 && e.line <= text[..n.min(text.len())].lines().count().max(1) + 1
                );
            } else if let Ok(b) = r {
                check_invariants(&b);
            }
        }
    }
}

#[test]
fn random_mutations_never_panic() {
    let excerpt = cmu_excerpt();
    let crlf_small = SMALL.replace('\n', "\r\n");
    let seeds: [&[u8]; 3] = [SMALL.as_bytes(), crlf_small.as_bytes(), excerpt.as_bytes()];
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let (mut oks, mut errs) = (0, 0);
    for i in 0..30_000 {
        let input = mutate(&mut rng, seeds[i % seeds.len()]);
        match bvh::parse_bytes(&input) {
            Ok(b) => {
                oks += 1;
                check_invariants(&b);
            }
            Err(e) => {
                errs += 1;
                assert!(e.line >= 1);
                let _ = e.to_string();
            }
        }
    }
    assert!(oks > 100 && errs > 10_000, "oks {oks}, errs {errs}");
}

#[test]
fn mutations_of_the_whole_file_never_panic() {
    let mut rng = XorShift(0x2545_f491_4f6c_dd1d);
    for _ in 0..40 {
        let input = mutate(&mut rng, F131_03.as_bytes());
        if let Ok(b) = bvh::parse_bytes(&input) {
            check_invariants(&b);
        }
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = XorShift(0xdead_beef_cafe_f00d);
    for _ in 0..20_000 {
        let len = rng.below(64);
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                // Mostly the bytes that BVH uses, sometimes anything.
                const ALPHABET: &[u8] = b"{} \n\r\t0123456789.-+eE:HIERARCHYROOTJOINTEnd SiteOFFSETCHANNELSMOTIONFrames:Time";
                if rng.below(8) == 0 { rng.next() as u8 } else { ALPHABET[rng.below(ALPHABET.len())] }
            })
            .collect();
        if let Ok(b) = bvh::parse_bytes(&bytes) {
            check_invariants(&b);
        }
        let _ = bvh::parse_bytes(&[b"HIERARCHY ROOT a { ".as_slice(), &bytes].concat());
    }
}
