"""LeanExecutor: the callbacks rclpy's executor would run, with entities changing as it spins."""

import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from robot_vib_ctrl.ros.executor import LeanExecutor


def _until(pred, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < deadline, 'timed out'
        time.sleep(0.005)


def test_lean_executor_runs_timers_messages_services_and_stops(ros_domain_id):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    a = rclpy.create_node('lean_a', context=ctx)
    b = rclpy.create_node('lean_b', context=ctx)
    got, ticks, later = [], [], []

    def on_timer():
        ticks.append(1)
        if len(ticks) == 3:          # entities change inside a callback
            a.destroy_timer(first)
            a.create_timer(0.01, lambda: later.append(1))

    first = a.create_timer(0.01, on_timer)
    a.create_subscription(Int32, 'lean_topic', lambda m: got.append(m.data), 100)
    a.create_service(Trigger, 'lean_srv', lambda req, res: setattr(res, 'success', True) or res)
    lean = LeanExecutor()
    lean.add_node(a)
    other = SingleThreadedExecutor(context=ctx)
    other.add_node(b)
    threads = [threading.Thread(target=lean.spin, daemon=True),
               threading.Thread(target=other.spin, daemon=True)]
    for t in threads:
        t.start()
    try:
        pub = b.create_publisher(Int32, 'lean_topic', 100)
        _until(lambda: pub.get_subscription_count() == 1)
        for i in range(50):
            pub.publish(Int32(data=i))
        _until(lambda: len(got) == 50)
        assert got == list(range(50))                  # every message, in order
        _until(lambda: len(later) >= 3)
        assert len(ticks) == 3                         # the destroyed timer never fired again
        cli = b.create_client(Trigger, 'lean_srv')
        assert cli.wait_for_service(timeout_sec=5.0)
        future = cli.call_async(Trigger.Request())
        _until(future.done)
        assert future.result().success
    finally:
        lean.shutdown()
        threads[0].join(timeout=2.0)
        assert not threads[0].is_alive()               # shutdown wakes a blocked wait
        other.shutdown(timeout_sec=2.0)
        a.destroy_node()
        b.destroy_node()
        rclpy.try_shutdown(context=ctx)
