"""10,000 commands through a channel that drops, duplicates, corrupts and reorders frames.

Both directions: 20 % dropped, 5 % duplicated, 5 % corrupted (one bit flipped), 10 %
reordered (held back up to 30 ms behind later frames), seeded. Sequence numbers start near
the top of the 16-bit range so they wrap. Simulated time, so it runs in seconds.
"""

from __future__ import annotations

import time

from floorpilot.link import FaultSpec, ResultCode, SenderConfig, Ticket
from floorpilot.link import protocol as wire
from floorpilot.navigation.commands import Move, Pan, Rotate

FAULTS = FaultSpec(drop=0.20, duplicate=0.05, corrupt=0.05, reorder=0.10)
N = 10_000
FIRST = 65_000  # 16-bit sequence numbers wrap after 536 commands


def _command(i: int):
    kind = i % 3
    if kind == 0:
        return Move(0.001 * (i % 7 + 1))
    if kind == 1:
        return Rotate(-0.002 * (i % 5 + 1))
    return Pan(0.01 * (i % 9))


def test_ten_thousand_commands_exactly_once_in_order_through_a_bad_channel(make_rig):
    rig = make_rig(FAULTS, FAULTS, seed=2024, sender=SenderConfig(first_ticket=FIRST))
    commands = [_command(i) for i in range(N)]
    submitted = 0

    def done() -> bool:
        nonlocal submitted
        while submitted < N:
            if not isinstance(rig.sender.submit(commands[submitted], rig.sim.now_s), Ticket):
                break  # the local queue is full: the rest waits
            submitted += 1
        return submitted == N and rig.sender.idle

    wall = time.perf_counter()
    assert rig.sim.run_until(done, timeout_s=5_000)
    wall = time.perf_counter() - wall

    # every command executed exactly once, in order (the board's own record)
    expected_seqs = [(FIRST + i) % wire.SEQ_MOD for i in range(N)]
    assert [r.seq for r in rig.records] == expected_seqs
    on_wire = [wire.command_from_wire(*wire.command_to_wire(c)) for c in commands]
    assert [r.command for r in rig.records] == on_wire
    assert all(r.result is ResultCode.DONE for r in rig.records)
    # and every result reported once, in order, on the PC
    results = rig.results()
    assert [r.ticket for r in results] == list(range(FIRST, FIRST + N))
    assert all(r.ok for r in results)

    h = rig.sender.health(rig.sim.now_s)
    up, down = rig.sim.up.stats(), rig.sim.down.stats()
    assert min(up.dropped, up.duplicated, up.corrupted, up.reordered) > 0
    assert min(down.dropped, down.duplicated, down.corrupted, down.reordered) > 0
    assert h.frames_bad > 0
    assert h.board_rx_bad > 0
    assert h.board_rx_dup > 0
    print(
        f"\nfault injection: {N} commands in {rig.sim.now_s:.1f} s simulated "
        f"({N / rig.sim.now_s:.1f} commands/s), {wall:.2f} s wall ({N / wall:.0f} commands/s)\n"
        f"  PC→board frames {up.frames_in}: dropped {up.dropped}, duplicated {up.duplicated}, "
        f"corrupted {up.corrupted}, reordered {up.reordered}\n"
        f"  board→PC frames {down.frames_in}: dropped {down.dropped}, duplicated "
        f"{down.duplicated}, corrupted {down.corrupted}, reordered {down.reordered}\n"
        f"  retransmissions {h.retransmissions} ({h.retransmissions / N:.2f}/command), "
        f"result queries {h.result_queries}, duplicates seen by PC {h.duplicates_seen} / by "
        f"board {h.board_rx_dup}, bad frames PC {h.frames_bad} / board {h.board_rx_bad}, "
        f"link downs {h.link_downs}, watchdog holds {rig.board.snapshot().watchdog_holds}, "
        f"srtt {h.rtt_smoothed_s * 1000:.1f} ms"
    )
