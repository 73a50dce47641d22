// Host tests of the sensor node's IMU drivers (firmware/sensor_node/lib/imu) against simulated
// register maps of the MPU-6050, ICM-20948 and AK09916, modelled on the datasheets the drivers cite:
// auto-incrementing burst reads, big-endian InvenSense data registers, little-endian AKM ones,
// register banks selected through REG_BANK_SEL, the AK09916 reachable only in bypass mode, and
// the resets. The checks are what the drivers wrote (configuration registers) and what they
// return from known register contents (byte order, axes, scaling).
#include <stdio.h>
#include <string.h>

#include "imu.h"
#include "imu_icm20948.h"
#include "imu_mpu6050.h"

static int checks = 0;
static int failures = 0;

#include "check.h"

// ---- simulated devices ------------------------------------------------------------------------

struct Device {
    virtual bool write(uint8_t reg, uint8_t value) = 0;
    virtual uint8_t read(uint8_t reg) = 0;
    virtual bool reachable() const { return true; }

protected:
    ~Device() {}
};

struct SimMpu6050 : Device {
    uint8_t regs[128];
    int resets = 0;
    uint8_t who_am_i = 0x68;
    SimMpu6050() { reset(); }
    void reset()
    {
        memset(regs, 0, sizeof regs);
        regs[0x6B] = 0x40; // PWR_MGMT_1 after reset: SLEEP (RM Register 107)
        regs[0x75] = who_am_i;
    }
    bool write(uint8_t reg, uint8_t value) override
    {
        if (reg >= 128) {
            return false;
        }
        if (reg == 0x6B && (value & 0x80)) {
            ++resets;
            reset();
            return true;
        }
        if (reg == 0x75) {
            return true; // read-only
        }
        regs[reg] = value;
        return true;
    }
    uint8_t read(uint8_t reg) override { return reg < 128 ? regs[reg] : 0; }
    void set16(uint8_t reg, int16_t v) // big-endian pair
    {
        regs[reg] = (uint8_t)((uint16_t)v >> 8);
        regs[reg + 1] = (uint8_t)((uint16_t)v & 0xFF);
    }
};

struct SimIcm20948 : Device {
    uint8_t banks[4][128];
    uint8_t bank = 0;
    int resets = 0;
    SimIcm20948() { reset(); }
    void reset()
    {
        memset(banks, 0, sizeof banks);
        bank = 0;
        banks[0][0x00] = 0xEA; // WHO_AM_I
        banks[0][0x06] = 0x41; // PWR_MGMT_1 after reset: SLEEP, CLKSEL = 1
        banks[0][0x05] = 0x40; // LP_CONFIG: I2C_MST_CYCLE
    }
    bool write(uint8_t reg, uint8_t value) override
    {
        if (reg == 0x7F) {
            bank = (uint8_t)((value >> 4) & 0x03);
            return true;
        }
        if (reg >= 128) {
            return false;
        }
        if (bank == 0 && reg == 0x06 && (value & 0x80)) {
            ++resets;
            reset();
            return true;
        }
        if (bank == 0 && reg == 0x00) {
            return true;
        }
        banks[bank][reg] = value;
        return true;
    }
    uint8_t read(uint8_t reg) override
    {
        if (reg == 0x7F) {
            return (uint8_t)(bank << 4);
        }
        return reg < 128 ? banks[bank][reg] : 0;
    }
    bool bypass() const { return (banks[0][0x0F] & 0x02) && !(banks[0][0x03] & 0x20); }
    void set16(uint8_t reg, int16_t v)
    {
        banks[0][reg] = (uint8_t)((uint16_t)v >> 8);
        banks[0][reg + 1] = (uint8_t)((uint16_t)v & 0xFF);
    }
};

struct SimAk09916 : Device {
    uint8_t regs[0x40];
    const SimIcm20948 *host;
    explicit SimAk09916(const SimIcm20948 *h) : host(h) { reset(); }
    void reset()
    {
        memset(regs, 0, sizeof regs);
        regs[0x00] = 0x48; // WIA1: company id
        regs[0x01] = 0x09; // WIA2: AK09916
    }
    bool reachable() const override { return host->bypass(); }
    bool write(uint8_t reg, uint8_t value) override
    {
        if (reg == 0x32 && (value & 0x01)) {
            reset();
            return true;
        }
        if (reg == 0x31 || reg == 0x32) {
            regs[reg] = value;
            return true;
        }
        return false; // other registers are read-only
    }
    uint8_t read(uint8_t reg) override
    {
        if (reg >= sizeof regs) {
            return 0;
        }
        uint8_t v = regs[reg];
        if (reg == 0x18) {
            regs[0x10] &= (uint8_t)~0x03; // reading ST2 ends the read cycle: DRDY and DOR clear
        }
        return v;
    }
    void measure(int16_t x, int16_t y, int16_t z, bool overflow = false)
    {
        const int16_t v[3] = {x, y, z};
        for (int i = 0; i < 3; ++i) {
            regs[0x11 + 2 * i] = (uint8_t)((uint16_t)v[i] & 0xFF); // little-endian
            regs[0x12 + 2 * i] = (uint8_t)((uint16_t)v[i] >> 8);
        }
        regs[0x18] = overflow ? 0x08 : 0x00;
        regs[0x10] |= 0x01;
    }
};

class SimBus : public I2cBus {
public:
    Device *devices[128] = {};
    int delays_ms = 0;
    bool writeRegister(uint8_t address, uint8_t reg, uint8_t value) override
    {
        Device *d = find(address);
        return d != nullptr && d->write(reg, value);
    }
    bool readRegisters(uint8_t address, uint8_t reg, uint8_t *out, uint8_t count) override
    {
        Device *d = find(address);
        if (d == nullptr) {
            return false;
        }
        for (uint8_t i = 0; i < count; ++i) {
            out[i] = d->read((uint8_t)(reg + i)); // auto-increment
        }
        return true;
    }
    void delayMs(uint16_t ms) override { delays_ms += ms; }

private:
    Device *find(uint8_t address) const
    {
        Device *d = address < 128 ? devices[address] : nullptr;
        return d != nullptr && d->reachable() ? d : nullptr;
    }
};

// ---- MPU-6050 -----------------------------------------------------------------------------------

static void test_mpu6050()
{
    SimMpu6050 dev;
    SimBus bus;
    bus.devices[0x68] = &dev;
    Mpu6050 imu(bus, 0x68);

    ImuConfig config = {200, 16, 2000};
    CHECK(imu.begin(config), "begin");
    CHECK(dev.resets == 1 && bus.delays_ms >= 100, "reset and wait");
    CHECK(dev.regs[0x6B] == 0x01, "PWR_MGMT_1 awake, PLL X gyro: %02x", dev.regs[0x6B]);
    CHECK(dev.regs[0x19] == 4 && imu.odrHz() == 200, "SMPLRT_DIV 4 -> 1 kHz / 5 = 200 Hz");
    CHECK(dev.regs[0x1A] == 2, "DLPF_CFG 2 (98 Hz <= 200 / 2): %u", dev.regs[0x1A]);
    CHECK(dev.regs[0x1B] == 0x18 && imu.gyrRangeDps() == 2000, "FS_SEL 3");
    CHECK(dev.regs[0x1C] == 0x18 && imu.accRangeG() == 16, "AFS_SEL 3");
    CHECK(dev.regs[0x38] == 0x01, "DATA_RDY_EN");
    CHECK(dev.regs[0x37] == 0x10, "INT_PIN_CFG");
    CHECK(imu.model() == 1 && !imu.hasMag() && imu.magRangeUt() == 0, "identity");

    // Requests between the part's settings round up to the next range; the rate to the nearest.
    ImuConfig odd = {100, 3, 300};
    CHECK(imu.begin(odd), "begin 2");
    CHECK(dev.regs[0x1B] == 0x08 && imu.gyrRangeDps() == 500, "300 dps -> 500");
    CHECK(dev.regs[0x1C] == 0x08 && imu.accRangeG() == 4, "3 g -> 4 g");
    CHECK(dev.regs[0x19] == 9 && imu.odrHz() == 100 && dev.regs[0x1A] == 3, "100 Hz: div 9, DLPF 42 Hz");
    ImuConfig fast = {1000, 2, 250};
    CHECK(imu.begin(fast) && dev.regs[0x19] == 0 && imu.odrHz() == 1000 && dev.regs[0x1A] == 1, "1 kHz");
    ImuConfig slow = {3, 2, 250};
    CHECK(imu.begin(slow) && dev.regs[0x19] == 255 && imu.odrHz() == 4, "slowest 1000/256: %u", imu.odrHz());

    // Data: one burst of 14 registers from 0x3B, big-endian.
    CHECK(imu.begin(config), "begin 3");
    dev.set16(0x3B, -2);
    dev.set16(0x3D, 16384);
    dev.set16(0x3F, -32768);
    dev.set16(0x41, -521); // TEMP_OUT: -521 / 340 + 36.53 = 34.998 degC
    dev.set16(0x43, 32767);
    dev.set16(0x45, 1);
    dev.set16(0x47, -300);
    ImuSample s;
    CHECK(imu.read(s), "read");
    CHECK(s.acc[0] == -2 && s.acc[1] == 16384 && s.acc[2] == -32768, "acc %d %d %d", s.acc[0], s.acc[1], s.acc[2]);
    CHECK(s.gyr[0] == 32767 && s.gyr[1] == 1 && s.gyr[2] == -300, "gyr %d %d %d", s.gyr[0], s.gyr[1], s.gyr[2]);
    CHECK(s.temperature_cdeg == 3500, "temperature %d", s.temperature_cdeg);
    CHECK(!imu.dataReady(), "not ready");
    dev.regs[0x3A] = 0x01;
    CHECK(imu.dataReady(), "ready");

    // Wrong part, or nothing on the bus.
    SimMpu6050 other;
    other.who_am_i = 0x70; // an MPU-6500 answers 0x70
    other.reset();
    SimBus bus2;
    bus2.devices[0x68] = &other;
    Mpu6050 wrong(bus2, 0x68);
    CHECK(!wrong.begin(config), "WHO_AM_I mismatch refused");
    Mpu6050 absent(bus2, 0x69);
    CHECK(!absent.begin(config), "absent refused");
}

// ---- ICM-20948 + AK09916 --------------------------------------------------------------------------

static void test_icm20948()
{
    SimIcm20948 dev;
    SimAk09916 mag(&dev);
    SimBus bus;
    bus.devices[0x69] = &dev;
    bus.devices[0x0C] = &mag;
    Icm20948 imu(bus, 0x69);

    // Leave the part in bank 2, as after a warm restart of the MCU.
    dev.bank = 2;
    ImuConfig config = {225, 8, 1000};
    CHECK(imu.begin(config), "begin");
    CHECK(dev.resets == 1, "reset");
    CHECK(dev.banks[0][0x06] == 0x01, "PWR_MGMT_1 awake, auto clock: %02x", dev.banks[0][0x06]);
    CHECK(dev.banks[0][0x07] == 0x00 && dev.banks[0][0x05] == 0x00, "all axes on, no duty cycle");
    CHECK(dev.banks[2][0x00] == 4 && imu.odrHz() == 220, "gyro div 4: 1100 / 5 = 220 Hz (%u, %u)",
          dev.banks[2][0x00], imu.odrHz());
    CHECK(dev.banks[2][0x10] == 0 && dev.banks[2][0x11] == 4, "accel div 4: 1125 / 5 = 225 Hz");
    CHECK(dev.banks[2][0x01] == ((3 << 3) | (2 << 1) | 1), "GYRO_CONFIG_1: DLPF 3, +-1000 dps: %02x",
          dev.banks[2][0x01]);
    CHECK(dev.banks[2][0x14] == ((2 << 3) | (2 << 1) | 1), "ACCEL_CONFIG: DLPF 2, +-8 g: %02x", dev.banks[2][0x14]);
    CHECK(dev.banks[2][0x09] == 0x01, "ODR_ALIGN_EN");
    CHECK(dev.banks[0][0x0F] == 0x12 && dev.banks[0][0x11] == 0x01 && (dev.banks[0][0x03] & 0x20) == 0,
          "bypass + raw data ready interrupt");
    CHECK(mag.regs[0x31] == 0x08, "AK09916 continuous 100 Hz");
    CHECK(imu.gyrRangeDps() == 1000 && imu.accRangeG() == 8 && imu.magRangeUt() == 4912 && imu.hasMag() &&
              imu.model() == 4,
          "announced configuration");

    // 200 Hz is not on the 1.1 kHz grid: 1100 / 6 = 183.3 Hz is nearer than 220 Hz.
    ImuConfig two_hundred = {200, 16, 2000};
    CHECK(imu.begin(two_hundred) && dev.banks[2][0x00] == 5 && imu.odrHz() == 183, "200 Hz -> %u Hz", imu.odrHz());
    CHECK(imu.begin(config), "begin again");

    // Data (begin() selected bank 2 for the rate registers; the data registers are in bank 0).
    CHECK(dev.bank == 0, "begin() ends in bank 0");
    dev.set16(0x2D, 100);
    dev.set16(0x2F, -200);
    dev.set16(0x31, 4096);
    dev.set16(0x33, -1);
    dev.set16(0x35, 32767);
    dev.set16(0x37, -32768);
    dev.set16(0x39, 3339); // 3339 / 333.87 + 21 = 31.001 degC
    mag.measure(30000, 200, -300);
    ImuSample s;
    CHECK(imu.read(s), "read");
    CHECK(s.acc[0] == 100 && s.acc[1] == -200 && s.acc[2] == 4096, "acc %d %d %d", s.acc[0], s.acc[1], s.acc[2]);
    CHECK(s.gyr[0] == -1 && s.gyr[1] == 32767 && s.gyr[2] == -32768, "gyr");
    CHECK(s.temperature_cdeg == 3100, "temperature %d", s.temperature_cdeg);
    // Magnetometer: Y and Z flipped into the IMU axes, 0.15 uT/LSB rescaled to +-4912 uT:
    // 30000 LSB = 4500 uT = 4500 / 4912 * 32768 = 30019.5 counts.
    CHECK(s.mag[0] == 30020 && s.mag[1] == -200 && s.mag[2] == 300, "mag %d %d %d", s.mag[0], s.mag[1],
          s.mag[2]);
    CHECK((mag.regs[0x10] & 0x01) == 0, "ST2 read: DRDY cleared");
    // No new magnetometer data: the last value is repeated.
    dev.set16(0x2D, 7);
    CHECK(imu.read(s) && s.acc[0] == 7 && s.mag[0] == 30020 && s.mag[2] == 300, "mag held");
    // Overflow (HOFL) reports the saturation marks.
    mag.measure(-5, 5, 100, true);
    CHECK(imu.read(s) && s.mag[0] == -32768 && s.mag[1] == -32768 && s.mag[2] == -32768,
          "overflow %d %d %d", s.mag[0], s.mag[1], s.mag[2]);
    CHECK(!imu.dataReady(), "not ready");
    dev.banks[0][0x1A] = 0x01;
    CHECK(imu.dataReady(), "RAW_DATA_0_RDY_INT");

    // Edge of the axis flip: -32768 cannot be negated in int16.
    int16_t raw[3] = {-32768, -32768, 32767};
    int16_t out[3];
    Icm20948::magToImuAxes(raw, out);
    CHECK(out[0] == -32768 && out[1] == 32767 && out[2] == -32768, "flip edges %d %d %d", out[0], out[1], out[2]);

    // Without bypass the AK09916 cannot be found; a missing magnetometer fails begin().
    SimIcm20948 dev2;
    SimBus bus2;
    bus2.devices[0x68] = &dev2;
    Icm20948 nomag(bus2, 0x68);
    CHECK(!nomag.begin(config) && !nomag.magPresent(), "no magnetometer refused");
}

int main()
{
    test_mpu6050();
    test_icm20948();
    printf("test_drivers: %d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
