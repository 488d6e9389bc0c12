// ESP32 + MPU-6050: streams the sensor's registers to imucal-ble in the wire
// format of examples/ble/PROTOCOL.md (version 1), over Bluetooth LE (NimBLE
// GATT notifications) or, with IMUCAL_TRANSPORT_SERIAL, as COBS frames over
// the USB serial port.
//
// Build: Arduino IDE or arduino-cli with the esp32 core (2.x) and the library
// NimBLE-Arduino 1.4.x. Wiring: MPU-6050 SDA -> GPIO 21, SCL -> GPIO 22,
// VCC -> 3V3, GND -> GND, AD0 -> GND (I2C address 0x68).
// Not compiled in CI; the host-side twin of the encoder below is
// imucal::ble::encode_packet(), tested against the decoder.

#include <Wire.h>

// #define IMUCAL_TRANSPORT_SERIAL 1   // uncomment for boards without BLE

#ifndef IMUCAL_TRANSPORT_SERIAL
#include <NimBLEDevice.h>
#endif

// ------------------------------------------------------------------ settings

static const uint8_t kMpuAddress = 0x68;
static const uint8_t kAccelRange = 0;  // AFS_SEL: 0 = ±2 g (16384 LSB/g) ... 3 = ±16 g
static const uint8_t kGyroRange = 0;   // FS_SEL: 0 = ±250 °/s (131 LSB/(°/s)) ... 3 = ±2000 °/s
static const uint32_t kSamplePeriodUs = 10000;  // 100 Hz (SMPLRT_DIV below must match)
static const uint32_t kMaxPacketAgeUs = 50000;  // send at least every 50 ms

static const char* kServiceUuid = "8e65ca46-d625-4273-9273-8767bf7d0001";
static const char* kSampleCharacteristicUuid = "8e65ca46-d625-4273-9273-8767bf7d0002";

// ------------------------------------------------------------------ wire format

static const uint8_t kProtocolVersion = 1;
static const uint8_t kFlagStreamStart = 0x01;
static const size_t kHeaderSize = 8;
static const size_t kSampleSize = 18;
static const size_t kMaxSamplesPerPacket = 13;
static const size_t kMaxPacketSize = kHeaderSize + kMaxSamplesPerPacket * kSampleSize;  // 242

static uint8_t packet[kMaxPacketSize];
static size_t packet_samples = 0;
static uint32_t packet_started_us = 0;
static uint16_t next_seq = 0;       // sequence number of the next sample (counts samples)
static bool first_packet = true;    // the stream-start flag goes on the first packet only
static size_t samples_per_packet = 1;

static void put_u16(uint8_t* p, uint16_t v) {
  p[0] = v & 0xFF;
  p[1] = v >> 8;
}
static void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (v >> (8 * i)) & 0xFF;
}

// Appends one sample: the registers are big-endian, the wire little-endian.
static void add_sample(uint32_t t_us, const uint8_t reg[14]) {
  if (packet_samples == 0) {
    packet[0] = kProtocolVersion;
    packet[1] = first_packet ? kFlagStreamStart : 0;
    put_u16(packet + 2, next_seq);
    packet[4] = kAccelRange;
    packet[5] = kGyroRange;
    packet[7] = 0;
    packet_started_us = t_us;
  }
  uint8_t* s = packet + kHeaderSize + packet_samples * kSampleSize;
  put_u32(s, t_us);
  // registers 0x3B..0x48: ACCEL_X, Y, Z, TEMP, GYRO_X, Y, Z (big-endian)
  const int order[7] = {0, 1, 2, 4, 5, 6, 3};  // wire: accel xyz, gyro xyz, temp
  for (int k = 0; k < 7; ++k) {
    const uint8_t* r = reg + 2 * order[k];
    s[4 + 2 * k] = r[1];
    s[5 + 2 * k] = r[0];
  }
  ++packet_samples;
  packet[6] = static_cast<uint8_t>(packet_samples);
}

static size_t packet_size() { return kHeaderSize + packet_samples * kSampleSize; }

static void packet_sent() {
  next_seq = static_cast<uint16_t>(next_seq + packet_samples);
  packet_samples = 0;
  first_packet = false;
}

// ------------------------------------------------------------------ MPU-6050

static bool mpu_write(uint8_t reg, uint8_t value) {
  Wire.beginTransmission(kMpuAddress);
  Wire.write(reg);
  Wire.write(value);
  return Wire.endTransmission() == 0;
}

static bool mpu_read(uint8_t reg, uint8_t* out, size_t n) {
  Wire.beginTransmission(kMpuAddress);
  Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return false;
  if (Wire.requestFrom(static_cast<int>(kMpuAddress), static_cast<int>(n)) != static_cast<int>(n))
    return false;
  for (size_t i = 0; i < n; ++i) out[i] = Wire.read();
  return true;
}

static bool mpu_init() {
  uint8_t who = 0;
  if (!mpu_read(0x75, &who, 1) || who != 0x68) return false;  // WHO_AM_I
  return mpu_write(0x6B, 0x01) &&             // PWR_MGMT_1: wake, clock = PLL with X gyro
         mpu_write(0x1A, 0x03) &&             // CONFIG: DLPF 44 Hz (gyro output 1 kHz)
         mpu_write(0x19, 9) &&                // SMPLRT_DIV: 1 kHz / (1 + 9) = 100 Hz
         mpu_write(0x1B, kGyroRange << 3) &&  // GYRO_CONFIG: FS_SEL
         mpu_write(0x1C, kAccelRange << 3);   // ACCEL_CONFIG: AFS_SEL
}

// ------------------------------------------------------------------ transports

#ifdef IMUCAL_TRANSPORT_SERIAL

static uint16_t crc16_ccitt(const uint8_t* d, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= static_cast<uint16_t>(d[i]) << 8;
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1;
  }
  return crc;
}

// COBS(packet, CRC-16 little-endian), then the 0x00 delimiter.
static void send_serial_frame(const uint8_t* pk, size_t n) {
  static uint8_t raw[kMaxPacketSize + 2];
  static uint8_t out[kMaxPacketSize + 2 + 2 + 1];
  memcpy(raw, pk, n);
  const uint16_t crc = crc16_ccitt(pk, n);
  raw[n] = crc & 0xFF;
  raw[n + 1] = crc >> 8;
  n += 2;
  size_t o = 1, code_pos = 0;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (raw[i] == 0) {
      out[code_pos] = code;
      code_pos = o++;
      code = 1;
    } else {
      out[o++] = raw[i];
      if (++code == 0xFF) {  // cannot happen below 254 bytes, kept for correctness
        out[code_pos] = code;
        code_pos = o++;
        code = 1;
      }
    }
  }
  out[code_pos] = code;
  out[o++] = 0;
  Serial.write(out, o);
}

static bool link_up() { return true; }
static void transport_begin() {
  Serial.begin(115200);
  samples_per_packet = kMaxSamplesPerPacket;
}
static void transport_send() { send_serial_frame(packet, packet_size()); }

#else  // BLE

static NimBLEServer* server = nullptr;
static NimBLECharacteristic* characteristic = nullptr;

class ServerCallbacks : public NimBLEServerCallbacks {
  void onConnect(NimBLEServer*, ble_gap_conn_desc*) override {}
  void onDisconnect(NimBLEServer*) override { NimBLEDevice::startAdvertising(); }
  // As many samples per notification as the negotiated ATT MTU allows (3 bytes of ATT header).
  void onMTUChange(uint16_t mtu, ble_gap_conn_desc*) override {
    const size_t room = mtu > 3 + kHeaderSize ? (mtu - 3 - kHeaderSize) / kSampleSize : 0;
    samples_per_packet = room < 1 ? 1 : (room > kMaxSamplesPerPacket ? kMaxSamplesPerPacket : room);
  }
};

static bool link_up() { return server && server->getConnectedCount() > 0; }

static void transport_begin() {
  Serial.begin(115200);
  NimBLEDevice::init("imucal-sensor");
  NimBLEDevice::setMTU(247);
  server = NimBLEDevice::createServer();
  server->setCallbacks(new ServerCallbacks());
  NimBLEService* service = server->createService(kServiceUuid);
  characteristic = service->createCharacteristic(
      kSampleCharacteristicUuid, NIMBLE_PROPERTY::READ | NIMBLE_PROPERTY::NOTIFY);
  service->start();
  NimBLEAdvertising* adv = NimBLEDevice::getAdvertising();
  adv->addServiceUUID(kServiceUuid);
  adv->setScanResponse(true);
  adv->start();
}

static void transport_send() {
  characteristic->setValue(packet, packet_size());
  characteristic->notify();
}

#endif

// ------------------------------------------------------------------ main loop

static uint32_t next_sample_us = 0;

void setup() {
  Wire.begin(21, 22, 400000);
  transport_begin();
  while (!mpu_init()) {
    Serial.println("imucal: MPU-6050 not found at 0x68, retrying");
    delay(1000);
  }
  next_sample_us = micros();
}

void loop() {
  const uint32_t now = micros();
  if (static_cast<int32_t>(now - next_sample_us) < 0) return;
  next_sample_us += kSamplePeriodUs;
  uint8_t reg[14];
  if (!mpu_read(0x3B, reg, sizeof reg)) {
    // A failed read loses this sample: send what is batched (its samples are
    // numbered by position), then advance the sequence so the reader reports
    // the missing sample as lost.
    if (packet_samples > 0 && link_up()) {
      transport_send();
      packet_sent();
    }
    next_seq = static_cast<uint16_t>(next_seq + packet_samples + 1);
    packet_samples = 0;
    return;
  }
  if (!link_up()) {
    // Nobody listens: keep counting samples, so a reconnecting reader sees the
    // samples missed during the outage as lost (the issue asks never to hide them).
    next_seq = static_cast<uint16_t>(next_seq + packet_samples + 1);
    packet_samples = 0;
    return;
  }
  add_sample(now, reg);
  if (packet_samples >= samples_per_packet || now - packet_started_us >= kMaxPacketAgeUs) {
    transport_send();
    packet_sent();
  }
}
