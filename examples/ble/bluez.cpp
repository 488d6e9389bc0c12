// imucal-ble scan / stream: BlueZ's D-Bus API through sdbus-c++, on the system
// bus (DBUS_SYSTEM_BUS_ADDRESS overrides its address), single-threaded: the
// connection's file descriptor is polled here and every callback runs on
// this thread.
#include <poll.h>

#include <sdbus-c++/sdbus-c++.h>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "transports.hpp"

namespace imucal::ble_app {
namespace {

using Props = std::map<std::string, sdbus::Variant>;
using Ifaces = std::map<std::string, Props>;
using Objects = std::map<sdbus::ObjectPath, Ifaces>;

constexpr const char* kBluez = "org.bluez";
constexpr const char* kAdapterIf = "org.bluez.Adapter1";
constexpr const char* kDeviceIf = "org.bluez.Device1";
constexpr const char* kServiceIf = "org.bluez.GattService1";
constexpr const char* kCharIf = "org.bluez.GattCharacteristic1";
constexpr const char* kPropsIf = "org.freedesktop.DBus.Properties";
constexpr const char* kObjMgrIf = "org.freedesktop.DBus.ObjectManager";

using Clock = std::chrono::steady_clock;

/// An error that ends the command, with its message.
struct Fatal {
  std::string message;
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string bus_address() {
  const char* a = std::getenv("DBUS_SYSTEM_BUS_ADDRESS");
  return a && *a ? a : "unix:path=/run/dbus/system_bus_socket (default)";
}

std::string dbus_text(const sdbus::Error& e) { return e.getName() + ": " + e.getMessage(); }

template <typename T>
std::optional<T> prop(const Props& p, const std::string& name) {
  auto it = p.find(name);
  if (it == p.end() || !it->second.template containsValueOfType<T>()) return std::nullopt;
  return it->second.template get<T>();
}

const Props* iface(const Ifaces& i, const std::string& name) {
  auto it = i.find(name);
  return it == i.end() ? nullptr : &it->second;
}

// Runs the callbacks of what has arrived, waiting at most `max_wait_s` for more.
void pump(sdbus::IConnection& c, double max_wait_s) {
  while (c.processPendingRequest()) {
  }
  const auto pd = c.getEventLoopPollData();
  int timeout_ms = static_cast<int>(std::max(0.0, max_wait_s) * 1000.0);
  if (auto rel = pd.getRelativeTimeout())
    timeout_ms = std::min<int>(timeout_ms, static_cast<int>((rel->count() + 999) / 1000));
  pollfd p{pd.fd, pd.events, 0};
  ::poll(&p, 1, timeout_ms);
  while (c.processPendingRequest()) {
  }
}

std::unique_ptr<sdbus::IConnection> connect_bus() {
  try {
    return sdbus::createSystemBusConnection();
  } catch (const sdbus::Error& e) {
    throw Fatal{"cannot connect to the D-Bus system bus at " + bus_address() + ": " + dbus_text(e)};
  }
}

Objects managed_objects(sdbus::IConnection& c) {
  auto root = sdbus::createProxy(c, kBluez, "/");
  Objects objs;
  try {
    root->callMethod("GetManagedObjects").onInterface(kObjMgrIf).storeResultsTo(objs);
  } catch (const sdbus::Error& e) {
    if (e.getName() == "org.freedesktop.DBus.Error.ServiceUnknown" ||
        e.getName() == "org.freedesktop.DBus.Error.NameHasNoOwner")
      throw Fatal{"BlueZ is not running: " + std::string(kBluez) + " is not on the system bus at " +
                  bus_address() + " (start it: systemctl start bluetooth)"};
    throw Fatal{"cannot list BlueZ objects: " + dbus_text(e)};
  }
  return objs;
}

// The first adapter, which must be powered.
std::string find_adapter(const Objects& objs) {
  for (const auto& [path, ifs] : objs) {
    const Props* a = iface(ifs, kAdapterIf);
    if (!a) continue;
    const auto powered = prop<bool>(*a, "Powered");
    if (!powered || !*powered)
      throw Fatal{"Bluetooth adapter " + std::string(path) +
                  " is powered off (switch it on: bluetoothctl power on)"};
    return path;
  }
  throw Fatal{"no Bluetooth adapter: BlueZ reports no " + std::string(kAdapterIf) +
              " (is a controller present? see bluetoothctl list)"};
}

struct DeviceInfo {
  std::string path, address, name;
  std::optional<std::int16_t> rssi;
  bool sensor = false;
};

DeviceInfo device_info(const std::string& path, const Props& d) {
  DeviceInfo i;
  i.path = path;
  i.address = prop<std::string>(d, "Address").value_or("?");
  i.name = prop<std::string>(d, "Name").value_or(prop<std::string>(d, "Alias").value_or(""));
  i.rssi = prop<std::int16_t>(d, "RSSI");
  for (const std::string& u :
       prop<std::vector<std::string>>(d, "UUIDs").value_or(std::vector<std::string>{}))
    if (lower(u) == ble::kServiceUuid) i.sensor = true;
  return i;
}

std::vector<DeviceInfo> devices_of(const Objects& objs, const std::string& adapter) {
  std::vector<DeviceInfo> out;
  for (const auto& [path, ifs] : objs) {
    const Props* d = iface(ifs, kDeviceIf);
    if (!d) continue;
    const auto owner = prop<sdbus::ObjectPath>(*d, "Adapter");
    if (owner && std::string(*owner) != adapter) continue;
    out.push_back(device_info(path, *d));
  }
  return out;
}

void start_discovery(sdbus::IConnection& c, const std::string& adapter) {
  auto a = sdbus::createProxy(c, kBluez, adapter);
  try {
    a->callMethod("StartDiscovery").onInterface(kAdapterIf);
  } catch (const sdbus::Error& e) {
    if (e.getName() == "org.bluez.Error.InProgress") return;  // someone else scans: fine
    if (e.getName() == "org.bluez.Error.NotReady")
      throw Fatal{"Bluetooth adapter " + adapter + " is not ready (powered off?): " + dbus_text(e)};
    throw Fatal{"cannot start discovery on " + adapter + ": " + dbus_text(e)};
  }
}

void stop_discovery(sdbus::IConnection& c, const std::string& adapter) {
  try {
    auto a = sdbus::createProxy(c, kBluez, adapter);
    a->callMethod("StopDiscovery").onInterface(kAdapterIf);
  } catch (const sdbus::Error&) {
    // not discovering (another client started it, or it ended): nothing to undo
  }
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// --------------------------------------------------------------------- stream

class Link {
 public:
  Link(sdbus::IConnection& c, StreamSink& s, const StreamOptions& o, std::string adapter)
      : c_(c), s_(s), o_(o), adapter_(std::move(adapter)), address_(upper(o.address)) {}

  // The device's object path; discovers it when BlueZ does not know it yet.
  void find_device() {
    for (const DeviceInfo& d : devices_of(managed_objects(c_), adapter_))
      if (upper(d.address) == address_) {
        device_ = d.path;
        return;
      }
    s_.note(address_ + " is not known to BlueZ yet; scanning for " + seconds(o_.scan_seconds));
    auto root = sdbus::createProxy(c_, kBluez, "/");
    root->uponSignal("InterfacesAdded")
        .onInterface(kObjMgrIf)
        .call([this](const sdbus::ObjectPath& path, const Ifaces& ifs) {
          if (const Props* d = iface(ifs, kDeviceIf))
            if (upper(prop<std::string>(*d, "Address").value_or("")) == address_) device_ = path;
        });
    root->finishRegistration();
    start_discovery(c_, adapter_);
    const auto end = Clock::now() + to_duration(o_.scan_seconds);
    while (device_.empty() && !g_stop && Clock::now() < end) pump(c_, 0.1);
    stop_discovery(c_, adapter_);
    if (device_.empty() && !g_stop)
      throw Fatal{"device " + address_ + " not found: not seen in a " + seconds(o_.scan_seconds) +
                  " scan (is it switched on, advertising and in range?)"};
  }

  // Connects, resolves the services, finds the characteristic, subscribes.
  // Throws Fatal for what retrying cannot fix (service or characteristic
  // missing); returns an error text for a failure worth retrying.
  std::optional<std::string> open() {
    connected_ = resolved_ = false;
    dev_ = sdbus::createProxy(c_, kBluez, device_);
    dev_->uponSignal("PropertiesChanged")
        .onInterface(kPropsIf)
        .call([this](const std::string& ifname, const Props& changed,
                     const std::vector<std::string>&) {
          if (ifname != kDeviceIf) return;
          if (auto v = prop<bool>(changed, "Connected")) connected_ = *v;
          if (auto v = prop<bool>(changed, "ServicesResolved")) resolved_ = *v;
        });
    dev_->finishRegistration();
    try {
      dev_->callMethod("Connect").onInterface(kDeviceIf).withTimeout(
          to_duration(o_.connect_timeout_s));
    } catch (const sdbus::Error& e) {
      const std::string m = lower(e.getMessage());
      const bool refused = m.find("refused") != std::string::npos ||
                           m.find("abort") != std::string::npos;
      return std::string(refused ? "connection refused by " : "cannot connect to ") + address_ +
             ": " + dbus_text(e);
    }
    connected_ = true;
    try {
      sdbus::Variant v = dev_->getProperty("ServicesResolved").onInterface(kDeviceIf);
      if (v.containsValueOfType<bool>() && v.get<bool>()) resolved_ = true;
    } catch (const sdbus::Error&) {
    }
    const auto end = Clock::now() + to_duration(o_.connect_timeout_s);
    while (!resolved_ && connected_ && !g_stop && Clock::now() < end) pump(c_, 0.1);
    if (g_stop) return std::nullopt;
    if (!connected_) return "the link to " + address_ + " dropped while resolving its services";
    if (!resolved_)
      return "the services of " + address_ + " were not resolved within " +
             seconds(o_.connect_timeout_s);

    const Objects objs = managed_objects(c_);
    std::string service, characteristic;
    std::vector<std::string> seen;
    for (const auto& [path, ifs] : objs) {
      const Props* sv = iface(ifs, kServiceIf);
      if (!sv) continue;
      const auto dev = prop<sdbus::ObjectPath>(*sv, "Device");
      if (!dev || std::string(*dev) != device_) continue;
      const std::string uuid = lower(prop<std::string>(*sv, "UUID").value_or(""));
      seen.push_back(uuid);
      if (uuid == ble::kServiceUuid) service = path;
    }
    if (service.empty()) {
      std::string list;
      for (const auto& u : seen) list += (list.empty() ? "" : ", ") + u;
      throw Fatal{address_ + " does not offer the imucal sensor service " + ble::kServiceUuid +
                  " (its services: " + (list.empty() ? "none" : list) + ")"};
    }
    std::vector<std::string> flags;
    for (const auto& [path, ifs] : objs) {
      const Props* ch = iface(ifs, kCharIf);
      if (!ch) continue;
      const auto svc = prop<sdbus::ObjectPath>(*ch, "Service");
      if (!svc || std::string(*svc) != service) continue;
      if (lower(prop<std::string>(*ch, "UUID").value_or("")) != ble::kSampleCharacteristicUuid)
        continue;
      characteristic = path;
      flags = prop<std::vector<std::string>>(*ch, "Flags").value_or(std::vector<std::string>{});
    }
    if (characteristic.empty())
      throw Fatal{"the imucal sensor service of " + address_ + " has no sample characteristic " +
                  ble::kSampleCharacteristicUuid};
    if (std::find(flags.begin(), flags.end(), "notify") == flags.end())
      throw Fatal{"the sample characteristic of " + address_ + " (" + characteristic +
                  ") does not notify"};

    chr_ = sdbus::createProxy(c_, kBluez, characteristic);
    chr_->uponSignal("PropertiesChanged")
        .onInterface(kPropsIf)
        .call([this](const std::string& ifname, const Props& changed,
                     const std::vector<std::string>&) {
          if (ifname != kCharIf) return;
          auto it = changed.find("Value");
          if (it == changed.end() || !it->second.containsValueOfType<std::vector<std::uint8_t>>())
            return;
          const auto bytes = it->second.get<std::vector<std::uint8_t>>();
          s_.on_packet(bytes.data(), bytes.size());
        });
    chr_->finishRegistration();
    try {
      chr_->callMethod("StartNotify").onInterface(kCharIf);
    } catch (const sdbus::Error& e) {
      chr_.reset();
      return "cannot subscribe to the notifications of " + address_ + ": " + dbus_text(e);
    }
    characteristic_ = characteristic;
    return std::nullopt;
  }

  // Receives until a limit, Ctrl-C or the link drops; true when it dropped.
  bool receive() {
    while (!g_stop && !s_.done()) {
      if (!connected_) return true;
      pump(c_, std::min(0.1, s_.seconds_left() + 0.001));
      s_.tick();
    }
    return false;
  }

  void close() {
    if (chr_) {
      try {
        chr_->callMethod("StopNotify").onInterface(kCharIf);
      } catch (const sdbus::Error&) {
      }
      chr_.reset();
    }
    if (dev_) {
      if (connected_) {
        try {
          dev_->callMethod("Disconnect").onInterface(kDeviceIf);
        } catch (const sdbus::Error&) {
        }
      }
      dev_.reset();
    }
  }

  void drop_proxies() {
    chr_.reset();
    dev_.reset();
  }

  // Waits `s` seconds, serving the bus; false when interrupted.
  bool wait(double s) {
    const auto end = Clock::now() + to_duration(s);
    while (!g_stop && !s_.done() && Clock::now() < end) {
      pump(c_, std::min(0.1, std::chrono::duration<double>(end - Clock::now()).count()));
      s_.tick();
    }
    return !g_stop && !s_.done();
  }

  const std::string& address() const { return address_; }
  const std::string& characteristic() const { return characteristic_; }

  static std::string seconds(double s) {
    std::ostringstream os;
    os << std::fixed << std::setprecision(1) << s << " s";
    return os.str();
  }
  static std::chrono::microseconds to_duration(double s) {
    return std::chrono::microseconds(static_cast<std::int64_t>(std::max(0.0, s) * 1e6));
  }

 private:
  sdbus::IConnection& c_;
  StreamSink& s_;
  const StreamOptions& o_;
  std::string adapter_, address_, device_, characteristic_;
  std::unique_ptr<sdbus::IProxy> dev_, chr_;
  bool connected_ = false, resolved_ = false;
};

}  // namespace

bool valid_address(const std::string& a) {
  if (a.size() != 17) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i % 3 == 2) {
      if (a[i] != ':') return false;
    } else if (!std::isxdigit(static_cast<unsigned char>(a[i]))) {
      return false;
    }
  }
  return true;
}

int run_scan(const ScanOptions& o) {
  try {
    if (!(o.seconds > 0.0)) throw Fatal{"--seconds must be positive"};
    auto c = connect_bus();
    const std::string adapter = find_adapter(managed_objects(*c));
    std::cerr << "imucal-ble: scanning on " << adapter << " for " << Link::seconds(o.seconds)
              << "\n";
    start_discovery(*c, adapter);
    const auto end = Clock::now() + Link::to_duration(o.seconds);
    while (!g_stop && Clock::now() < end)
      pump(*c, std::min(0.1, std::chrono::duration<double>(end - Clock::now()).count()));
    stop_discovery(*c, adapter);
    auto devs = devices_of(managed_objects(*c), adapter);
    std::sort(devs.begin(), devs.end(), [](const DeviceInfo& a, const DeviceInfo& b) {
      if (a.sensor != b.sensor) return a.sensor;
      return a.rssi.value_or(-32768) > b.rssi.value_or(-32768);
    });
    std::size_t sensors = 0;
    std::cout << std::left << std::setw(19) << "address" << std::setw(6) << "RSSI"
              << "name\n";
    for (const DeviceInfo& d : devs) {
      std::cout << std::setw(19) << d.address << std::setw(6)
                << (d.rssi ? std::to_string(*d.rssi) : std::string("-")) << std::setw(24)
                << (d.name.empty() ? std::string("(no name)") : d.name)
                << (d.sensor ? " [imucal sensor]" : "") << "\n";
      if (d.sensor) ++sensors;
    }
    std::cout << devs.size() << " device" << (devs.size() == 1 ? "" : "s") << ", " << sensors
              << " with the imucal sensor service" << std::endl;
    return 0;
  } catch (const Fatal& f) {
    std::cerr << "imucal-ble: error: " << f.message << "\n";
  } catch (const sdbus::Error& e) {
    std::cerr << "imucal-ble: error: D-Bus: " << dbus_text(e) << "\n";
  }
  return kExitError;
}

int run_stream(const StreamOptions& o, StreamSink& s) {
  std::unique_ptr<sdbus::IConnection> c;  // outlives the link's proxies
  std::unique_ptr<Link> link;
  std::string reason = "stopped";
  int rc = 0;
  try {
    c = connect_bus();
    const std::string adapter = find_adapter(managed_objects(*c));
    link = std::make_unique<Link>(*c, s, o, adapter);
    link->find_device();
    if (g_stop) {
      s.print_summary("interrupted");
      return 0;
    }
    if (auto err = link->open()) throw Fatal{*err};
    if (!g_stop)
      s.note("streaming from " + link->address() + " (characteristic " + link->characteristic() +
             ")");
    while (true) {
      if (!link->receive()) break;
      // The link dropped: reconnect with back-off.
      link->drop_proxies();
      double wait = o.backoff_initial_s;
      int attempt = 0;
      s.note("link to " + link->address() + " lost; reconnecting in " + Link::seconds(wait));
      s.on_link_lost();
      bool back = false;
      while (!back) {
        if (!link->wait(wait)) break;
        ++attempt;
        if (auto err = link->open()) {
          link->drop_proxies();
          if (o.max_reconnects >= 0 && attempt > o.max_reconnects)
            throw Fatal{"giving up after " + std::to_string(attempt) +
                        " reconnection attempts: " + *err};
          wait = std::min(o.backoff_max_s, wait * 2.0);
          s.note("reconnection attempt " + std::to_string(attempt) + " failed (" + *err +
                 "); next in " + Link::seconds(wait));
        } else {
          back = true;
        }
      }
      if (!back) break;
      s.on_link_restored();
      s.note("reconnected to " + link->address() + " after " + std::to_string(attempt) +
             " attempt" + (attempt == 1 ? "" : "s"));
    }
    reason = g_stop ? "interrupted" : "limit reached";
    link->close();
  } catch (const Fatal& f) {
    s.fail_transport(f.message);
    reason = "error";
    rc = kExitError;
  } catch (const sdbus::Error& e) {
    s.fail_transport("D-Bus: " + dbus_text(e));
    reason = "error";
    rc = kExitError;
  }
  if (link) link->drop_proxies();
  if (s.samples() > 0 || rc == 0) s.print_summary(reason);
  return rc;
}

}  // namespace imucal::ble_app
