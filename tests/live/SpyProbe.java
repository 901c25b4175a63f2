// SpyProbe: runs lcm-spy (lcm.spy.Spy, the main the lcm-spy script starts) in this JVM, prints
// READY once its window is up and subscribed, then reads lcm-spy's own channel table off the
// window until every channel named has at least MIN messages (exit 0) or TIMEOUT seconds
// passed (exit 1), and prints one line per row of the table:
//   ROW <channel> <type column> <messages received> <undecodable>
// The type column is the class lcm-spy found for the channel's fingerprint in the types jar on
// the class path, or "?? <fingerprint>" when it has none: tests/live/test_spy.py checks it.
//   java -cp LCM_JARS:TYPES_JAR:DIR SpyProbe TIMEOUT MIN CHANNEL[,CHANNEL...] [lcm-spy options]
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.util.ArrayList;
import java.util.Arrays;
import java.util.List;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
    static JTable find(Component c) {
        if (c instanceof JTable) {
            return (JTable) c;
        }
        if (c instanceof Container) {
            for (Component k : ((Container) c).getComponents()) {
                JTable t = find(k);
                if (t != null) {
                    return t;
                }
            }
        }
        return null;
    }

    /* the table's rows as {channel, type, count, undecodable}, or null without a table */
    static List<String[]> rows() throws Exception {
        final List<String[]> out = new ArrayList<>();
        final boolean[] found = {false};
        SwingUtilities.invokeAndWait(() -> {
            for (Frame f : Frame.getFrames()) {
                JTable t = find(f);
                if (t == null) {
                    continue;
                }
                found[0] = true;
                TableModel m = t.getModel();
                for (int r = 0; r < m.getRowCount(); r++) {
                    out.add(new String[] {String.valueOf(m.getValueAt(r, 0)), String.valueOf(m.getValueAt(r, 1)),
                                          String.valueOf(m.getValueAt(r, 2)).trim(),
                                          String.valueOf(m.getValueAt(r, 7)).trim()});
                }
            }
        });
        return found[0] ? out : null;
    }

    public static void main(String[] args) throws Exception {
        if (args.length < 3) {
            System.err.println("usage: SpyProbe TIMEOUT MIN CHANNEL[,CHANNEL...] [lcm-spy options]");
            System.exit(2);
        }
        final long deadline = System.nanoTime() + (long) (Double.parseDouble(args[0]) * 1e9);
        final long min = Long.parseLong(args[1]);
        final List<String> want = Arrays.asList(args[2].split(","));
        lcm.spy.Spy.main(Arrays.copyOfRange(args, 3, args.length));
        System.out.println(rows() == null ? "NO-TABLE" : "READY");
        System.out.flush();
        List<String[]> rs = null;
        boolean done = false;
        while (!done && System.nanoTime() < deadline) {
            Thread.sleep(200);
            rs = rows();
            int ok = 0;
            for (String[] r : rs == null ? new ArrayList<String[]>() : rs) {
                if (want.contains(r[0]) && Long.parseLong(r[2]) >= min) {
                    ok++;
                }
            }
            done = ok == want.size();
        }
        for (String[] r : rs == null ? new ArrayList<String[]>() : rs) {
            System.out.println("ROW\t" + String.join("\t", r));
        }
        System.out.println(done ? "DONE" : "TIMEOUT");
        System.out.flush();
        System.exit(done ? 0 : 1);
    }
}
