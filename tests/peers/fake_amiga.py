"""A fake farm-ng Amiga on the vendor's own SDK, for furrow's peer tests.

Two EventServices as on the robot's brain, built with farm-ng-core's EventServiceGrpc and
farm-ng-amiga's messages: `canbus` takes Twist2d requests on /twist (decoded by the SDK from
the request's URI, as the robot's canbus service decodes them) and `filter` publishes
FilterState on /state at 20 Hz. Behind them a unicycle with the Amiga's speed limits, which
stops when twists stop arriving (after --command-timeout). Listens on 127.0.0.1 only,
prints `ready` once serving and `twist SPEED YAW_RATE` for every command it takes, and exits
by itself after --lifetime seconds. The filter's position carries seeded noise (--noise, a
standard deviation in metres). With --state FILE the robot's pose is kept in FILE (written
at every step, read at the start), so a fake killed and started again stands where the
robot stood: the robot outlives its services.

With --gps-port, a third service, `gps`, publishes farm-ng-amiga's GpsFrame on /pvt at
10 Hz: the antenna (--antenna FORWARD LEFT, metres from the robot's centre) on a
geo-referenced field (--crs, --origin EASTING NORTHING, --azimuth DEGREES, as a furrow field
file has them) whose frame is not the filter's world frame (--field-from-world X Y YAW_RAD),
carried to latitude and longitude in degrees by pyproj, with --gps-noise metres of noise.
"""

import argparse
import asyncio
import math
import os
import random
import time

import grpc
from farm_ng.canbus.canbus_pb2 import Twist2d
from farm_ng.core.event_service import EventServiceGrpc
from farm_ng.core.event_service_pb2 import EventServiceConfig
from farm_ng.core.lie_pb2 import Isometry3F64, QuaternionF64, Rotation3F64
from farm_ng.core.linalg_pb2 import Vec3F64, VecXF64
from farm_ng.core.pose_pb2 import Pose
from farm_ng.filter.filter_pb2 import FilterState
from farm_ng.gps.gps_pb2 import GpsFrame, GpsFrameStatus
from google.protobuf.empty_pb2 import Empty


class Robot:
    def __init__(self, x, y, yaw, noise):
        self.x, self.y, self.yaw = x, y, yaw
        self.twist = (0.0, 0.0)
        self.twist_at = None
        self.noise = noise
        self.rng = random.Random(1)

    def save(self, path):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write(f"{self.x!r} {self.y!r} {self.yaw!r}\n")
        os.replace(tmp, path)

    def step(self, dt, command_timeout):
        fresh = self.twist_at is not None and time.monotonic() - self.twist_at <= command_timeout
        v, w = self.twist if fresh else (0.0, 0.0)
        v = max(-0.5, min(1.0, v))
        w = max(-math.radians(30), min(math.radians(30), w))
        mid = self.yaw + 0.5 * w * dt
        self.x += v * math.cos(mid) * dt
        self.y += v * math.sin(mid) * dt
        self.yaw += w * dt

    def state(self):
        half = self.yaw / 2.0
        pose = Pose(
            a_from_b=Isometry3F64(
                rotation=Rotation3F64(
                    unit_quaternion=QuaternionF64(imag=Vec3F64(z=math.sin(half)), real=math.cos(half))
                ),
                translation=Vec3F64(
                    x=self.x + self.rng.gauss(0.0, self.noise), y=self.y + self.rng.gauss(0.0, self.noise)
                ),
            ),
            frame_a="world",
            frame_b="robot",
        )
        return FilterState(
            pose=pose,
            has_converged=True,
            is_calibrated=True,
            uncertainty_diagonal=VecXF64(data=[max(self.noise, 0.01), max(self.noise, 0.01), 0.01]),
            heading=self.yaw,
        )


class Gps:
    """The antenna's fixes on a geo-referenced field, from the robot's pose in the world."""

    def __init__(self, args):
        import pyproj

        self.to_wgs84 = pyproj.Transformer.from_crs(args.crs, "EPSG:4326", always_xy=True)
        self.origin = args.origin
        self.azimuth = math.radians(args.azimuth)
        self.field_from_world = args.field_from_world
        self.antenna = args.antenna
        self.noise = args.gps_noise
        self.rng = random.Random(2)

    def fix(self, robot):
        fx, fy, fyaw = self.field_from_world
        c, s = math.cos(fyaw), math.sin(fyaw)
        x = fx + c * robot.x - s * robot.y
        y = fy + s * robot.x + c * robot.y
        yaw = fyaw + robot.yaw
        forward, left = self.antenna
        x += math.cos(yaw) * forward - math.sin(yaw) * left + self.rng.gauss(0.0, self.noise)
        y += math.sin(yaw) * forward + math.cos(yaw) * left + self.rng.gauss(0.0, self.noise)
        # The field's +y runs at the azimuth, clockwise from grid north; +x 90 degrees on.
        a = self.azimuth
        easting = self.origin[0] + x * math.cos(a) + y * math.sin(a)
        northing = self.origin[1] - x * math.sin(a) + y * math.cos(a)
        lon, lat = self.to_wgs84.transform(easting, northing)
        return GpsFrame(
            latitude=lat,
            longitude=lon,
            horizontal_accuracy=max(self.noise, 0.005),
            position_mode=3,
            status=GpsFrameStatus(gnss_fix_ok=True, diff_soln=True),
        )


async def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--canbus-port", type=int, required=True)
    parser.add_argument("--filter-port", type=int, required=True)
    parser.add_argument("--x", type=float, default=0.0)
    parser.add_argument("--y", type=float, default=0.0)
    parser.add_argument("--yaw", type=float, default=0.0)
    parser.add_argument("--command-timeout", type=float, default=0.5)
    parser.add_argument("--lifetime", type=float, default=30.0)
    parser.add_argument("--noise", type=float, default=0.0)
    parser.add_argument("--state", default=None)
    parser.add_argument("--gps-port", type=int, default=None)
    parser.add_argument("--crs", default=None)
    parser.add_argument("--origin", type=float, nargs=2, default=None)
    parser.add_argument("--azimuth", type=float, default=0.0)
    parser.add_argument("--field-from-world", type=float, nargs=3, default=(0.0, 0.0, 0.0))
    parser.add_argument("--antenna", type=float, nargs=2, default=(0.0, 0.0))
    parser.add_argument("--gps-noise", type=float, default=0.01)
    args = parser.parse_args()

    x, y, yaw = args.x, args.y, args.yaw
    if args.state and os.path.exists(args.state):
        with open(args.state) as f:
            x, y, yaw = (float(v) for v in f.read().split())
    robot = Robot(x, y, yaw, args.noise)
    canbus = EventServiceGrpc(grpc.aio.server(), EventServiceConfig(name="canbus", port=args.canbus_port))
    filt = EventServiceGrpc(grpc.aio.server(), EventServiceConfig(name="filter", port=args.filter_port))

    async def on_request(event, message):
        if event.uri.path == "/twist" and isinstance(message, Twist2d):
            robot.twist = (message.linear_velocity_x, message.angular_velocity)
            robot.twist_at = time.monotonic()
            print(f"twist {message.linear_velocity_x:.3f} {message.angular_velocity:.3f}", flush=True)
        return Empty()

    canbus.add_request_reply_handler(on_request)
    services = [(canbus, args.canbus_port), (filt, args.filter_port)]
    gps = None
    if args.gps_port is not None:
        gps = Gps(args)
        gps_service = EventServiceGrpc(grpc.aio.server(), EventServiceConfig(name="gps", port=args.gps_port))
        services.append((gps_service, args.gps_port))
    # Loopback only (EventServiceGrpc.serve would listen on every interface).
    for service, port in services:
        service.server.add_insecure_port(f"127.0.0.1:{port}")
        await service.server.start()
    print("ready", flush=True)

    started = time.monotonic()
    period = 0.02
    tick = 0
    while time.monotonic() - started < args.lifetime:
        robot.step(period, args.command_timeout)
        if args.state:
            robot.save(args.state)
        if tick % 2 == 0:
            await filt.publish("/state", robot.state())
        if gps is not None and tick % 5 == 0:
            await gps_service.publish("/pvt", gps.fix(robot))
        tick += 1
        await asyncio.sleep(period)
    for service, _ in services:
        await service.server.stop(grace=0.2)


if __name__ == "__main__":
    asyncio.run(main())
