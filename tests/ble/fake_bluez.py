#!/usr/bin/env python3
"""A fake BlueZ (org.bluez) on the bus DBUS_SYSTEM_BUS_ADDRESS names, for the
imucal-ble tests: one adapter (hci0), two LE devices that appear on discovery,
the sensor's GATT service and notify characteristic, and a scripted packet
sequence (tests/ble/imucal_packets.py) with a gap, malformed packets and a
dropped link. Prints "ready" when it owns org.bluez.

Usage: fake_bluez.py MODE    MODE: normal | endless | no-adapter | adapter-off |
                                   refuse | no-service | no-char | script

MODE script plays the JSON file IMUCAL_FAKE_SCRIPT instead: a list of
["packet", HEX], ["disconnect"] and ["pause", FILE] (the notifications stop until
FILE exists: the test's hand-shake with its keystrokes), one event every
IMUCAL_FAKE_PERIOD_MS (default 15)."""
import os
import sys

import dbus
import dbus.mainloop.glib
import dbus.service
from gi.repository import GLib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from imucal_packets import CHAR_UUID, SERVICE_UUID, ble_script, packet  # noqa: E402

MODE = sys.argv[1] if len(sys.argv) > 1 else "normal"
OM = "org.freedesktop.DBus.ObjectManager"
PROPS = "org.freedesktop.DBus.Properties"
ADAPTER = "/org/bluez/hci0"
SENSOR = "AA:BB:CC:DD:EE:01"
OTHER = "AA:BB:CC:DD:EE:02"
PERIOD_MS = int(os.environ.get("IMUCAL_FAKE_PERIOD_MS", "15"))


def load_script():
    if MODE != "script":
        return ble_script()[0]
    import json
    out = []
    for ev in json.load(open(os.environ["IMUCAL_FAKE_SCRIPT"])):
        out.append(("packet", bytes.fromhex(ev[1])) if ev[0] == "packet" else tuple(ev))
    return out


class Failed(dbus.DBusException):
    _dbus_error_name = "org.bluez.Error.Failed"


class NotReady(dbus.DBusException):
    _dbus_error_name = "org.bluez.Error.NotReady"


class Obj(dbus.service.Object):
    """An object with properties on one interface, listed by the root's ObjectManager."""

    def __init__(self, root, path, iface, props):
        self.root, self.path, self.iface, self.props = root, path, iface, props
        super().__init__(root.bus, path)

    @dbus.service.method(PROPS, in_signature="ss", out_signature="v")
    def Get(self, iface, name):
        return self.props[name]

    @dbus.service.method(PROPS, in_signature="s", out_signature="a{sv}")
    def GetAll(self, iface):
        return self.props if iface == self.iface else {}

    @dbus.service.method(PROPS, in_signature="ssv")
    def Set(self, iface, name, value):
        self.set(name, value)

    @dbus.service.signal(PROPS, signature="sa{sv}as")
    def PropertiesChanged(self, iface, changed, invalidated):
        pass

    def set(self, name, value):
        self.props[name] = value
        self.PropertiesChanged(self.iface, {name: value}, dbus.Array([], signature="s"))


class Root(dbus.service.Object):
    def __init__(self, bus):
        self.bus = bus
        self.objects = {}
        super().__init__(bus, "/")

    def add(self, obj, announce=True):
        self.objects[obj.path] = obj
        if announce:
            self.InterfacesAdded(dbus.ObjectPath(obj.path), {obj.iface: obj.props})

    def remove(self, path):
        obj = self.objects.pop(path)
        obj.remove_from_connection()
        self.InterfacesRemoved(dbus.ObjectPath(path), dbus.Array([obj.iface], signature="s"))

    @dbus.service.method(OM, out_signature="a{oa{sa{sv}}}")
    def GetManagedObjects(self):
        return {dbus.ObjectPath(p): {o.iface: o.props} for p, o in self.objects.items()}

    @dbus.service.signal(OM, signature="oa{sa{sv}}")
    def InterfacesAdded(self, path, ifaces):
        pass

    @dbus.service.signal(OM, signature="oas")
    def InterfacesRemoved(self, path, ifaces):
        pass


class Adapter(Obj):
    def __init__(self, root, powered):
        super().__init__(root, ADAPTER, "org.bluez.Adapter1", {
            "Address": "00:1A:7D:DA:71:13", "Name": "fake-hci0", "Powered": dbus.Boolean(powered),
            "Discovering": dbus.Boolean(False)})
        self.devices_added = False

    @dbus.service.method("org.bluez.Adapter1")
    def StartDiscovery(self):
        if not self.props["Powered"]:
            raise NotReady("Resource Not Ready")
        self.set("Discovering", dbus.Boolean(True))
        if not self.devices_added:
            self.devices_added = True
            GLib.timeout_add(100, self.discover)

    @dbus.service.method("org.bluez.Adapter1")
    def StopDiscovery(self):
        self.set("Discovering", dbus.Boolean(False))

    @dbus.service.method("org.bluez.Adapter1", in_signature="a{sv}")
    def SetDiscoveryFilter(self, f):
        pass

    def discover(self):
        uuids = [SERVICE_UUID] if MODE != "no-service" else ["0000180f-0000-1000-8000-00805f9b34fb"]
        self.root.add(Device(self.root, SENSOR, "imucal-sensor", -52, uuids))
        self.root.add(Device(self.root, OTHER, "Other Watch", -71,
                             ["0000180d-0000-1000-8000-00805f9b34fb"]))
        return False


class Device(Obj):
    def __init__(self, root, address, name, rssi, uuids):
        path = ADAPTER + "/dev_" + address.replace(":", "_")
        super().__init__(root, path, "org.bluez.Device1", {
            "Address": address, "Name": name, "Alias": name, "RSSI": dbus.Int16(rssi),
            "UUIDs": dbus.Array(uuids, signature="s"), "Adapter": dbus.ObjectPath(ADAPTER),
            "Connected": dbus.Boolean(False), "ServicesResolved": dbus.Boolean(False)})
        self.gatt = []

    @dbus.service.method("org.bluez.Device1")
    def Connect(self):
        if MODE == "refuse":
            raise Failed("Connection refused (111)")
        self.set("Connected", dbus.Boolean(True))
        GLib.timeout_add(50, self.resolve)

    @dbus.service.method("org.bluez.Device1")
    def Disconnect(self):
        self.drop()

    def resolve(self):
        svc_uuid = "0000180f-0000-1000-8000-00805f9b34fb" if MODE == "no-service" else SERVICE_UUID
        svc = Obj(self.root, self.path + "/service0010", "org.bluez.GattService1", {
            "UUID": svc_uuid, "Device": dbus.ObjectPath(self.path), "Primary": dbus.Boolean(True)})
        self.root.add(svc)
        self.gatt = [svc.path]
        if MODE != "no-char":
            ch = Characteristic(self.root, svc.path + "/char0011", svc.path)
            self.root.add(ch)
            self.gatt.append(ch.path)
        self.set("ServicesResolved", dbus.Boolean(True))
        return False

    def drop(self):
        for p in reversed(self.gatt):
            obj = self.root.objects.get(p)
            if isinstance(obj, Characteristic):
                obj.stop()
            self.root.remove(p)
        self.gatt = []
        self.set("ServicesResolved", dbus.Boolean(False))
        self.set("Connected", dbus.Boolean(False))


class Characteristic(Obj):
    script, pos = None, 0  # shared over reconnections: the device keeps its place

    def __init__(self, root, path, service):
        super().__init__(root, path, "org.bluez.GattCharacteristic1", {
            "UUID": CHAR_UUID, "Service": dbus.ObjectPath(service),
            "Flags": dbus.Array(["read", "notify"], signature="s"),
            "Notifying": dbus.Boolean(False), "Value": dbus.Array([], signature="y")})
        self.timer = None
        if Characteristic.script is None:
            Characteristic.script = load_script()

    @dbus.service.method("org.bluez.GattCharacteristic1")
    def StartNotify(self):
        self.set("Notifying", dbus.Boolean(True))
        if self.timer is None:
            self.timer = GLib.timeout_add(PERIOD_MS, self.tick)

    @dbus.service.method("org.bluez.GattCharacteristic1")
    def StopNotify(self):
        self.stop()
        self.set("Notifying", dbus.Boolean(False))

    def stop(self):
        if self.timer is not None:
            GLib.source_remove(self.timer)
            self.timer = None

    def notify(self, data):
        self.set("Value", dbus.Array([dbus.Byte(b) for b in data], signature="y"))

    def tick(self):
        if MODE == "endless":
            n = Characteristic.pos
            self.notify(packet(3 * n, 3, 1 if n == 0 else 0))
            Characteristic.pos += 1
            return True
        script = Characteristic.script
        if Characteristic.pos >= len(script):
            return True  # the script is over: stay connected, send nothing
        ev = script[Characteristic.pos]
        if ev[0] == "pause":
            if not os.path.exists(ev[1]):
                return True  # wait for the test
            Characteristic.pos += 1
            return True
        Characteristic.pos += 1
        if ev[0] == "packet":
            self.notify(ev[1])
            return True
        # ("disconnect",): the link drops; the device goes on sampling meanwhile
        self.timer = None
        dev = self.root.objects[self.path.rsplit("/", 2)[0]]
        GLib.idle_add(lambda: dev.drop() and False)
        return False


def main():
    dbus.mainloop.glib.DBusGMainLoop(set_as_default=True)
    bus = dbus.SystemBus()
    root = Root(bus)
    if MODE != "no-adapter":
        root.add(Adapter(root, powered=MODE != "adapter-off"), announce=False)
    name = dbus.service.BusName("org.bluez", bus)  # noqa: F841 (kept alive)
    print("ready", flush=True)
    GLib.MainLoop().run()


if __name__ == "__main__":
    main()
