"""studies/profile_machine_code.py's own arithmetic: which loops of a disassembly are the hottest and what marks
them (the profile itself needs perf and gdb on a running process, so it is a study, not a test)."""

from study_script import load_study_script


def load_script():
    return load_study_script("profile_machine_code")


LISTING = [
    (0x100, "mov    0x8(%rsp),%rax"),
    (0x104, "vmulsd %xmm1,%xmm2,%xmm3"),  # outer loop starts
    (0x108, "vdivsd %xmm1,%xmm2,%xmm3"),  # inner loop starts
    (0x10C, "lock cmpxchg %rdx,(%rsi)"),
    (0x110, "jne    0x108"),  # inner loop's back edge
    (0x114, "cmp    $0x10,%r10"),
    (0x118, "jb     0x104"),  # outer loop's back edge
    (0x11C, "ret"),
]


def test_the_hottest_loops_are_found_innermost_first_with_their_markers():
    script = load_script()
    counts = {0x108: 60, 0x10C: 30, 0x114: 5, 0x104: 5, 0x100: 100}
    loops = script.hottest_loops(LISTING, counts, 4)
    spans = [(first, last) for _, first, last, _ in loops]
    assert spans == [(0x104, 0x118)]  # the inner loop is not well inside the outer one: one loop
    samples, _, _, instructions = loops[0]
    assert samples == 100  # 5 + 60 + 30 + 5: the code the outer back edge closes, the instruction before it not
    _, marks, _ = script.describe(instructions)
    assert marks["divisions"] == 1 and marks["atomic updates"] == 1 and marks["compares with 16"] == 1


def test_an_inner_loop_well_inside_its_outer_loop_is_listed_apart_and_an_overlapping_one_is_not():
    script = load_script()
    listing = [(0x200 + 4 * k, "vaddsd %xmm1,%xmm2,%xmm3") for k in range(64)]
    listing[40] = (0x2A0, "jne    0x280")  # an inner loop of 9 instructions
    listing[63] = (0x2FC, "jmp    0x200")  # the outer loop round all 64
    listing[50] = (0x2C8, "jne    0x290")  # a loop that starts inside the inner one and ends outside it
    counts = {0x284: 70, 0x2B0: 20, 0x200: 10}
    loops = script.hottest_loops(listing, counts, 4)
    assert [(first, last) for _, first, last, _ in loops] == [(0x200, 0x2FC), (0x280, 0x2A0)]
    assert [samples for samples, _, _, _ in loops] == [100, 70]
    assert script.apart_or_inside(0x280, 0x2A0, 0x200, 0x2FC)
    assert not script.apart_or_inside(0x290, 0x2C8, 0x280, 0x2A0)


def test_an_objdump_listing_is_read_instruction_by_instruction():
    listing = (
        "/tmp/code.bin:     file format binary\n\n"
        "Disassembly of section .data:\n\n"
        "0000000000001000 <.data>:\n"
        "    1000:\t48 8b 07             \tmov    (%rdi),%rax\n"
        "    1003:\t48 b8 00 00 00 00 01 \tmovabs $0x100000000,%rax\n"
        "    100a:\t00 00 00 \n"
        "    100d:\tc3                   \tret\n"
    )
    rows = load_script().parse_listing(listing)
    assert rows == [(0x1000, "mov    (%rdi),%rax"), (0x1003, "movabs $0x100000000,%rax"), (0x100D, "ret")]
